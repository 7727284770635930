"""The world a simulator run starts in: plant parameters, disturbances and initial state.

`STARTS` is the one definition of the airborne starts, the paper's cases among them (world
ENU, m and rad): the in-process scenarios of `qspse.scenarios` build on it, so
`python -m sitl --scenario case2p` and `qspse case 2p` start from the same state and meet
the same swing pulse.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from sitl.physics import ForcePulse, Plant, PlantParams, SwingPulse, Wind

if TYPE_CHECKING:
    from sitl.options import SimOptions

ORIGIN = (0.0, 0.0, 0.0)
#: the paper's case 2 release: alpha = beta = 45 deg, rad
RELEASE_SWING = (math.pi / 4.0, math.pi / 4.0)
#: the paper's case 2 variant: a 1 s square pulse of 2 rad/s^2 on both swing accelerations at 5 s
CASE2_PULSE = SwingPulse(start=5.0, duration=1.0, alpha_acc=2.0, beta_acc=2.0)


@dataclass(frozen=True)
class Start:
    """An airborne start: quadrotor position (m, world ENU), swing (alpha, beta) in rad, the load
    hanging at its static stretch, everything at rest, and the disturbances of the scenario."""

    pos: tuple[float, float, float] = ORIGIN
    swing: tuple[float, float] = (0.0, 0.0)
    swing_pulses: tuple[SwingPulse, ...] = ()

    def initial(self) -> dict:
        """Keyword arguments of Plant.reset for this start."""
        return {"pos": self.pos, "swing": self.swing}


#: airborne starts by --scenario name; case1..case3 are the paper's
STARTS: dict[str, Start] = {
    "hover": Start(pos=(0.0, 0.0, 2.0)),
    "case1": Start(),
    "case2": Start(swing=RELEASE_SWING),
    "case2p": Start(swing=RELEASE_SWING, swing_pulses=(CASE2_PULSE,)),
    "case3": Start(),
}


def plant_params(opts: SimOptions) -> PlantParams:
    """Plant parameters: the defaults with the user's load mass and cable k, c, L0."""
    return replace(PlantParams(), m=opts.load_mass, k=opts.cable_k, c=opts.cable_c, L0=opts.cable_l0)


def build_plant(opts: SimOptions) -> Plant:
    """A plant with the run's parameters, disturbances and initial state, at t = 0."""
    wind = Wind(mean=opts.wind, gust=opts.gust, seed=opts.seed) if (any(opts.wind) or opts.gust > 0.0) else None
    start = STARTS.get(opts.scenario)
    pulses = (
        tuple(ForcePulse(s, d, (fx, fy, fz)) for s, d, fx, fy, fz in opts.force_pulses)
        + tuple(SwingPulse(s, d, a, b) for s, d, a, b in opts.swing_pulses)
        + (start.swing_pulses if start else ())
    )
    ground = opts.ground if opts.ground is not None else opts.scenario == "ground"
    plant = Plant(
        params=plant_params(opts),
        model=opts.model,
        integrator=opts.integrator,
        dt=opts.period_us * 1e-6 / opts.substeps,
        ground=ground,
        wind=wind,
        pulses=pulses,
    )
    if start is None:  # "ground"
        x, y = (opts.pos[0], opts.pos[1]) if opts.pos is not None else (0.0, 0.0)
        plant.reset_on_ground(pos_xy=(x, y), yaw=opts.yaw)
    else:
        plant.reset(
            pos=opts.pos if opts.pos is not None else start.pos,
            euler=(0.0, 0.0, opts.yaw),
            swing=opts.swing if opts.swing is not None else start.swing,
        )
    return plant
