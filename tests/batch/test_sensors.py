"""Sensor realism: delays and seeded noise on position, velocity, attitude, rates and swing, the same for a
vehicle alone or in a batch; campaigns fly every controller with the typical sensors by default."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from common.sensors import IDEAL_SENSORS, SENSOR_SETS, TYPICAL_SENSORS, SensorErrors
from qspse.campaign import Axis, Campaign, draws, fly_batch, fly_single
from qspse.simulate import MeasurementErrors


def test_delays_are_whole_steps_per_channel_group_and_hold_the_first_value():
    e = SensorErrors(pos_delay=0.003, att_delay=0.001, swing_delay=0.005)
    m = MeasurementErrors(e, [0, 1], 0.001)
    outs = [m(np.full((14, 2), float(k))) for k in range(10)]
    for k, out in enumerate(outs):
        assert np.all(out[0:6] == max(k - 3, 0)) and np.all(out[6:12] == max(k - 1, 0))
        assert np.all(out[12:14] == max(k - 5, 0))


def test_noise_is_white_with_the_given_sigma_and_seeded_per_vehicle():
    e = SensorErrors(pos_noise=0.01, vel_noise=0.02, att_noise=0.003, rate_noise=0.015, swing_noise=0.008)
    sigma = np.array([0.01] * 3 + [0.02] * 3 + [0.003] * 3 + [0.015] * 3 + [0.008] * 2)
    batch = MeasurementErrors(e, [3, 4, 5], 0.001)
    alone = MeasurementErrors(e, [4], 0.001)
    zeros = np.zeros((14, 3))
    got = np.array([batch(zeros) for _ in range(4000)])  # (steps, 14, 3)
    mine = np.array([alone(zeros[:, :1]) for _ in range(4000)])
    assert np.array_equal(got[:, :, 1:2], mine)  # vehicle 4 measures the same in a batch and alone
    for v in range(3):
        assert np.allclose(got[:, :, v].std(axis=0), sigma, rtol=0.05)
        assert np.all(np.abs(got[:, :, v].mean(axis=0)) < 4 * sigma / np.sqrt(4000))
    assert not np.array_equal(got[:, :, 0], got[:, :, 2])  # each run its own noise
    lag1 = np.mean(got[1:, 0, 0] * got[:-1, 0, 0]) / got[:, 0, 0].var()
    assert abs(lag1) < 0.05  # white


def test_typical_sensors_are_documented_and_campaigns_fly_them_by_default():
    assert SENSOR_SETS["typical"] is TYPICAL_SENSORS and IDEAL_SENSORS.ideal and not TYPICAL_SENSORS.ideal
    for name in ("pos_noise", "vel_noise", "att_noise", "rate_noise", "swing_noise", "pos_delay", "swing_delay"):
        assert getattr(TYPICAL_SENSORS, name) > 0.0, name
    assert Campaign().sensors == "typical" and Campaign().base().sensors == TYPICAL_SENSORS
    assert Campaign.from_json({**Campaign().to_json(), "sensors": None} | {"sensors": "ideal"}).sensors == "ideal"
    old = Campaign().to_json()
    del old["sensors"]
    assert Campaign.from_json(old).sensors == "ideal"  # a campaign.json of before the sensor sets
    with pytest.raises(ValueError, match="unknown sensor set"):
        Campaign(sensors="perfect").base()


@pytest.mark.parametrize("controller", ["nftsmc", "pid-lqr"])
def test_batch_with_typical_sensors_equals_the_single_runs_and_differs_from_ideal(controller):
    c = Campaign(runs=2, duration=2.0, seed=4, controller=Axis(levels=(controller,)), swing_deg=Axis(levels=(10.0,)))
    base, ds = c.base(), draws(c)
    rows = fly_batch(base, ds)
    for row, d in zip(rows, ds):
        single = fly_single(base, d)
        for key, want in single.items():
            if isinstance(want, float):
                assert row[key] == pytest.approx(want, abs=1e-9), key
    ideal = fly_batch(replace(c, sensors="ideal").base(), ds)
    assert rows[0]["max_swing_deg.alpha"] != pytest.approx(ideal[0]["max_swing_deg.alpha"], abs=1e-6)


def test_sensor_errors_are_ideal_only_with_every_field_zero():
    import dataclasses

    assert SensorErrors().ideal
    for f in dataclasses.fields(SensorErrors):
        assert not SensorErrors(**{f.name: 0.001}).ideal, f.name
