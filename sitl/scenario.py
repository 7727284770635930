"""The plant a simulator run starts from: parameters, disturbances and initial state from SimOptions."""
from __future__ import annotations

import math
from dataclasses import replace

from sitl.options import SimOptions
from sitl.physics import ForcePulse, Plant, PlantParams, SwingPulse, Wind

#: airborne starts: (position, swing) in world ENU, m and rad (the paper's cases start at the origin)
AIRBORNE = {
    "hover": ((0.0, 0.0, 2.0), (0.0, 0.0)),
    "case1": ((0.0, 0.0, 0.0), (0.0, 0.0)),
    "case2": ((0.0, 0.0, 0.0), (math.pi / 4.0, math.pi / 4.0)),
    "case3": ((0.0, 0.0, 0.0), (0.0, 0.0)),
}


def plant_params(opts: SimOptions) -> PlantParams:
    """Plant parameters: the defaults with the user's load mass and cable k, c, L0."""
    return replace(PlantParams(), m=opts.load_mass, k=opts.cable_k, c=opts.cable_c, L0=opts.cable_l0)


def build_plant(opts: SimOptions) -> Plant:
    """A plant with the run's parameters, disturbances and initial state, at t = 0."""
    wind = Wind(mean=opts.wind, gust=opts.gust, seed=opts.seed) if (any(opts.wind) or opts.gust > 0.0) else None
    pulses = tuple(ForcePulse(s, d, (fx, fy, fz)) for s, d, fx, fy, fz in opts.force_pulses) + tuple(
        SwingPulse(s, d, a, b) for s, d, a, b in opts.swing_pulses)
    ground = opts.ground if opts.ground is not None else opts.scenario == "ground"
    plant = Plant(params=plant_params(opts), model=opts.model, integrator=opts.integrator,
                  dt=opts.period_us * 1e-6 / opts.substeps, ground=ground, wind=wind, pulses=pulses)
    if opts.scenario == "ground":
        x, y = (opts.pos[0], opts.pos[1]) if opts.pos is not None else (0.0, 0.0)
        plant.reset_on_ground(pos_xy=(x, y), yaw=opts.yaw)
    else:
        pos, swing = AIRBORNE[opts.scenario]
        plant.reset(pos=opts.pos if opts.pos is not None else pos, euler=(0.0, 0.0, opts.yaw),
                    swing=opts.swing if opts.swing is not None else swing)
    return plant
