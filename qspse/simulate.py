"""In-process closed loop: a scenario's plant driven by one controller.

Two plant setups: "paper" (the paper's: Euler attitude model, forward Euler at the scenario
step, torques applied directly) and "rigid" (quaternion rigid body with motor lag,
semi-implicit Euler, the command turned into four clamped rotor speeds by the allocation).

The measurement is built from the plant's outputs (position, velocity, Euler angles, body
rates, swing angles); the controller never sees the swing rates, the load mass or the cable
tension. The hot loop records the raw state and the command only; the derived columns
(angles, swing, cable, energies) are computed after the run with the numpy functions of
`sitl.physics.batch`.
"""
from __future__ import annotations

from array import array
from dataclasses import dataclass
from struct import Struct

import numpy as np

from autopilot.control import Controller, Measurement, make_controller
from qspse.scenarios import Scenario
from sitl.physics import Plant
from common.allocation import rotors_from_wrench
from sitl.physics.batch import (BatchParams, body_rates_from_euler_rates, cable_geometry, cable_tension,
                                euler_from_quaternion, kinetic_energy, swing_of)

SETUPS = {"paper": ("euler", "euler"), "rigid": ("rigid", "semi-implicit")}  #: setup -> (model, integrator)

#: recorded columns, in order (world ENU, rad, m, N, J)
COLUMNS = ("t", "x", "y", "z", "x_ref", "y_ref", "z_ref", "phi", "theta", "psi",
           "alpha", "beta", "cable_length", "tension", "force_est", "length_est",
           "ke_quad", "ke_load", "ke_total", "thrust")


@dataclass
class Trace:
    """The recorded run: one row per step, columns named in COLUMNS."""

    scenario: Scenario
    controller: str
    data: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        """One column by name."""
        return self.data[:, COLUMNS.index(name)]


def make_plant(sc: Scenario, setup: str = "paper") -> Plant:
    """The plant of a scenario in one of SETUPS, reset to the scenario's initial state."""
    if setup not in SETUPS:
        raise ValueError(f"unknown plant setup {setup!r}; known: {', '.join(SETUPS)}")
    model, integrator = SETUPS[setup]
    plant = Plant(params=sc.params, model=model, integrator=integrator, dt=sc.dt, ground=False,
                  wind=sc.wind, pulses=sc.pulses)
    plant.reset(**sc.initial)
    return plant


def run(sc: Scenario, controller: str | Controller = "nftsmc", gains: dict[str, float] | None = None,
        setup: str = "paper") -> Trace:
    """Fly scenario sc with a controller (a name or an instance) on a plant setup; record every step."""
    ctrl = make_controller(controller, sc.params.vehicle_model, gains) if isinstance(controller, str) else controller
    ctrl.reset()
    plant = make_plant(sc, setup)
    airframe = sc.params.airframe
    if setup == "paper":
        step = plant.step_wrench
    else:
        step_rotors = plant.step_rotors

        def step(thrust: float, torque: tuple[float, float, float]) -> None:
            step_rotors(rotors_from_wrench(airframe, thrust, torque))
    dt, ref_at, update, sensors, estimates = sc.dt, sc.reference, ctrl.update, plant.sensors, ctrl.estimates
    steps = int(round(sc.duration / dt))
    # the loop records only the raw state and the reference point (packed into bytes: no Python
    # object per step for the garbage collector to walk), the estimates and the thrust of each
    # step; every derived column is computed from them after the run, vectorised
    pack = Struct(f"{len(plant.y) + 3}d").pack
    rows: list[bytes] = []
    record, ests, thrusts = rows.append, [], array("d")
    for i in range(steps):
        t = i * dt
        ref = ref_at(t)
        record(pack(*plant.y, *ref.pos))
        ests.append(estimates())
        cmd = update(Measurement(t, *sensors()), ref, dt)
        thrusts.append(cmd.thrust)
        step(cmd.thrust, cmd.torque)
    record(pack(*plant.y, *ref_at(steps * dt).pos))
    ests.append(estimates())
    thrusts.append(np.nan)
    name = controller if isinstance(controller, str) else ctrl.name
    table = np.frombuffer(b"".join(rows)).reshape(steps + 1, -1).T
    return Trace(sc, name, _columns(plant, table[:-3], table[-3:], ests, np.frombuffer(thrusts), dt))


def _columns(plant: Plant, y: np.ndarray, refs: np.ndarray, ests: list[dict[str, float]], thrusts: np.ndarray,
             dt: float) -> np.ndarray:
    """The Trace table (rows of COLUMNS) of recorded states y (state rows, steps), reference positions
    (3, steps), estimates and thrusts, as the plant's outputs and the controller's estimates give them."""
    p = BatchParams([plant.params])
    if plant.model == "euler":
        euler, rates = y[12:15], body_rates_from_euler_rates(y[12:15], y[15:18])
    else:
        euler, rates = euler_from_quaternion(y[12:16]), y[16:19]
    length, n, ldot = cable_geometry(y)
    n_rows = y.shape[1]
    swing = swing_of(n) if plant.params.has_load else np.zeros((2, n_rows))
    force = [e.get("cable_force", np.nan) for e in ests]
    est_length = [e.get("cable_length", np.nan) for e in ests]
    cols = (np.arange(n_rows) * dt, y[0], y[1], y[2], *refs, *euler, *swing, length,
            cable_tension(p, length, ldot), force, est_length, *kinetic_energy(p, y, rates), thrusts)
    return np.column_stack([np.asarray(c, dtype=float) for c in cols])
