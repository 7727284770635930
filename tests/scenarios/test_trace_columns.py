"""simulate.run derives its columns after the run; they equal the plant's and controller's own outputs step by step."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from autopilot.control import Measurement, make_controller
from common.allocation import rotors_from_wrench
from qspse.scenarios import scenario
from qspse.simulate import COLUMNS, make_plant, run


def stepwise(key: str, controller: str, setup: str, seconds: float) -> np.ndarray:
    """The Trace table built the direct way: every column read from Plant properties each step."""
    sc = replace(scenario(key), duration=seconds)
    plant, ctrl = make_plant(sc, setup), make_controller(controller, sc.params.vehicle_model)
    rows = []
    steps = round(seconds / sc.dt)
    for i in range(steps + 1):
        t = i * sc.dt
        ref = sc.reference(t)
        est = ctrl.estimates()
        row = (
            t,
            *plant.pos,
            *ref.pos,
            *plant.euler,
            *(plant.swing or (0.0, 0.0)),
            plant.cable_length,
            plant.tension,
            est.get("cable_force", np.nan),
            est.get("cable_length", np.nan),
            *plant.kinetic_energy,
        )
        if i == steps:
            rows.append((*row, np.nan))
            break
        cmd = ctrl.update(Measurement(t, plant.pos, plant.vel, plant.euler, plant.body_rates, plant.swing), ref, sc.dt)
        rows.append((*row, cmd.thrust))
        if setup == "paper":
            plant.step_wrench(cmd.thrust, cmd.torque)
        else:
            plant.step_rotors(rotors_from_wrench(sc.params.airframe, cmd.thrust, cmd.torque))
    return np.array(rows)


@pytest.mark.parametrize(
    "key, controller, setup",
    [("1", "nftsmc", "paper"), ("3", "lsmc", "rigid"), ("noload", "pid-lqr", "paper"), ("2p", "energy", "rigid")],
)
def test_run_columns_equal_the_plant_outputs_read_each_step(key, controller, setup):
    want = stepwise(key, controller, setup, 1.5)
    got = run(replace(scenario(key), duration=1.5), controller, setup=setup).data
    assert got.shape == want.shape == (1501, len(COLUMNS))
    assert np.array_equal(np.isnan(got), np.isnan(want))
    assert np.nanmax(np.abs(got - want)) < 1e-12
    assert np.ptp(got[:, COLUMNS.index("phi")]) > 1e-3  # the vehicle moved: the comparison is not of constants


def test_sensors_give_what_the_properties_give():
    for setup in ("paper", "rigid"):
        plant = make_plant(scenario("2"), setup)
        for _ in range(200):
            plant.step_wrench(25.0, (0.01, -0.02, 0.003))
        assert plant.sensors() == (plant.pos, plant.vel, plant.euler, plant.body_rates, plant.swing)
    plant = make_plant(scenario("noload"))
    assert plant.sensors()[4] is None
