"""In-process closed loop: a scenario's plant driven by one controller.

Two plant setups: "paper" (the paper's: Euler attitude model, forward Euler at the scenario
step, torques applied directly) and "rigid" (quaternion rigid body with motor lag,
semi-implicit Euler, the command turned into four clamped rotor speeds by the allocation).

The measurement is built from the plant's outputs (position, velocity, Euler angles, body
rates, swing angles); the controller never sees the swing rates, the load mass or the cable
tension. The hot loop uses plain floats and tuples.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autopilot.control import Controller, Measurement, make_controller
from qspse.scenarios import Scenario
from sitl.physics import Plant
from sitl.physics.allocation import rotors_from_wrench
from sitl.physics.dynamics import Dynamics, cable_geometry, cable_tension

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
    ctrl = make_controller(controller, sc.params, gains) if isinstance(controller, str) else controller
    ctrl.reset()
    plant = make_plant(sc, setup)
    params, has_load, swing, swing_of = sc.params, sc.params.has_load, None, Dynamics.swing_of
    if setup == "paper":
        step = plant.step_wrench
    else:
        step_rotors = plant.step_rotors

        def step(thrust: float, torque: tuple[float, float, float]) -> None:
            step_rotors(rotors_from_wrench(params, thrust, torque))
    dt, ref_at, update = sc.dt, sc.reference, ctrl.update
    steps = int(round(sc.duration / dt))
    rows = []
    append = rows.append
    for i in range(steps + 1):
        t = i * dt
        ref = ref_at(t)
        # the cable geometry once a step: swing, length and tension all come from it
        length, nx, ny, nz, ldot = cable_geometry(plant.y)
        if has_load:
            swing = swing_of(nx, ny, nz)
        pos, euler = plant.pos, plant.euler
        est = ctrl.estimates()
        ke = plant.kinetic_energy
        sw = swing or (0.0, 0.0)
        cable = (length, cable_tension(params, length, ldot), est.get("cable_force", np.nan),
                 est.get("cable_length", np.nan))
        if i == steps:
            append((t, *pos, *ref.pos, *euler, *sw, *cable, *ke, np.nan))
            break
        cmd = update(Measurement(t, pos, plant.vel, euler, plant.body_rates, swing), ref, dt)
        append((t, *pos, *ref.pos, *euler, *sw, *cable, *ke, cmd.thrust))
        step(cmd.thrust, cmd.torque)
    name = controller if isinstance(controller, str) else ctrl.name
    return Trace(sc, name, np.array(rows, dtype=float))
