"""The batched sliding-mode controllers give, vehicle by vehicle, the single controllers' commands."""
from __future__ import annotations

import numpy as np
import pytest

from autopilot.control import Measurement, Reference, make_controller
from autopilot.control.batch import BatchLaw, batch_controller
from sitl.physics import PlantParams
from sitl.physics.batch import euler_rates_from_body_rates

PARAMS = [PlantParams(), PlantParams(m=0.3, k=10.0), PlantParams(m=0.0), PlantParams(m=0.9, c=8.0)]
GAINS = {"nftsmc": [None, {"NFT_XY_K": 2.5, "NFT_SW_FF": 0.0}, None, {"NFT_TILT_MAX": 0.3, "NFT_OBS_W0": 20.0}],
         "lsmc": [None, {"LSM_Z_K": 3.0}, None, {"LSM_SW_FF": 0.5}],
         "pid-lqr": [None, {"PID_XY_P": 2.0, "PID_I_MAX": 0.05}, None, {"PID_TILT_MAX": 0.3}],
         "energy": [None, {"ENG_LAMBDA": 0.5}, {"ENG_GAMMA": 1.0}, {"ENG_OBS_W0": 20.0, "ENG_LAMBDA": -0.3}]}


@pytest.mark.parametrize("law", ["nftsmc", "lsmc", "pid-lqr", "energy"])
def test_batch_controller_matches_single_controllers(law):
    singles = [make_controller(law, p.vehicle_model, g) for p, g in zip(PARAMS, GAINS[law])]
    batch = batch_controller([make_controller(law, p.vehicle_model, g) for p, g in zip(PARAMS, GAINS[law])])
    has_swing = np.array([p.has_load for p in PARAMS])
    rng = np.random.default_rng(1)
    dt = 0.001
    for k in range(300):
        pos = rng.normal(0.0, 1.0, (3, 4))
        vel = rng.normal(0.0, 0.5, (3, 4))
        euler = rng.normal(0.0, 0.2, (3, 4))
        rates = rng.normal(0.0, 0.5, (3, 4))
        swing = 0.3 * np.sin(0.01 * k + np.arange(8).reshape(2, 4))
        ref = Reference(pos=(1.0, 2.0, 3.0 + 0.001 * k), vel=(0.1, 0.0, 0.2),
                        acc=(2.0 * np.sin(0.02 * k), 0.05 + np.cos(0.02 * k), 0.1), yaw=0.3)  # moving swing reference
        thrust, torque = batch.update(pos, vel, euler, euler_rates_from_body_rates(euler, rates), swing,
                                      has_swing, ref, dt)
        for v, ctrl in enumerate(singles):
            meas = Measurement(k * dt, tuple(pos[:, v]), tuple(vel[:, v]), tuple(euler[:, v]), tuple(rates[:, v]),
                               tuple(swing[:, v]) if has_swing[v] else None)
            cmd = ctrl.update(meas, ref, dt)
            assert thrust[v] == pytest.approx(cmd.thrust, abs=1e-9)
            assert np.allclose(torque[:, v], cmd.torque, atol=1e-9, rtol=0)
    if law == "pid-lqr":  # no estimates
        assert singles[0].estimates() == {} and np.all(np.isnan(batch.estimates()["cable_force"]))
        return
    for v, ctrl in enumerate(singles):
        est = ctrl.estimates()
        assert batch.estimates()["cable_force"][v] == pytest.approx(est["cable_force"], abs=1e-9)
        assert batch.estimates()["cable_length"][v] == pytest.approx(est["cable_length"], abs=1e-9)
    assert np.ptp(batch.estimates()["cable_force"]) > 0.0  # the estimates adapted, differently per vehicle


def test_mixed_laws_in_one_batch_are_refused():
    p = PlantParams()
    with pytest.raises(ValueError, match="one law"):
        BatchLaw([make_controller("nftsmc", p.vehicle_model), make_controller("lsmc", p.vehicle_model)])
    with pytest.raises(ValueError, match="no batched form"):
        batch_controller([make_controller("nftsmc", p.vehicle_model), make_controller("pid-lqr", p.vehicle_model)])
