"""The paper's scenarios (MODEL.md section 6), one definition used by every runner.

A scenario holds the plant parameters, the initial state, the reference trajectory with its
derivatives, the disturbances, the duration and the step. Cases (15 s at 1 ms, no wind):
1 hover at (2, 2, 2) from rest at the origin; 2 release of the load from alpha = beta = pi/4
with the quadrotor held at the origin; '2p' the same with a 1 s square pulse of 2 rad/s^2
on both swing accelerations at t = 5 s; 3 the spiral (2 sin t, 2 cos t, 0.5 t); 'noload'
case 1's flight with no load attached (m = 0).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable

from autopilot.control.base import Reference
from sitl.physics import PlantParams, SwingPulse, Wind


@dataclass(frozen=True)
class Scenario:
    """One closed-loop experiment; times in s, world ENU."""

    key: str  #: '1', '2', '2p', '3', 'noload'
    title: str
    reference: Callable[[float], Reference]  #: t (s) -> reference point
    params: PlantParams = PlantParams()
    initial: dict = field(default_factory=dict)  #: keyword arguments of Plant.reset
    pulses: tuple = ()
    wind: Wind | None = None  #: steady wind and gusts acting on both bodies; None: still air
    duration: float = 15.0
    dt: float = 0.001
    target: tuple[float, float, float] | None = None  #: set point of a regulation task; None when tracking
    estimate_time: float = 15.0  #: when the force / length estimates are judged, s
    swing_after_release: bool = False  #: judge the maximum swing only after the first zero crossing


def constant(pos: tuple[float, float, float]) -> Callable[[float], Reference]:
    """A fixed set point (zero velocity and acceleration, yaw 0)."""
    ref = Reference(pos=pos)
    return lambda t: ref


def spiral(t: float) -> Reference:
    """The paper's case 3 reference (2 sin t, 2 cos t, 0.5 t) with its derivatives."""
    s, c = math.sin(t), math.cos(t)
    return Reference(pos=(2.0 * s, 2.0 * c, 0.5 * t), vel=(2.0 * c, -2.0 * s, 0.5),
                     acc=(-2.0 * s, -2.0 * c, 0.0))


def _build() -> dict[str, Scenario]:
    hover = (2.0, 2.0, 2.0)
    origin = (0.0, 0.0, 0.0)
    release = {"swing": (math.pi / 4, math.pi / 4)}
    case2 = Scenario("2", "Case 2: anti-swing from alpha = beta = 45 deg", constant(origin),
                     initial=release, target=origin, swing_after_release=True)
    out = [
        Scenario("1", "Case 1: hover at (2, 2, 2)", constant(hover), target=hover),
        case2,
        replace(case2, key="2p", title="Case 2 with a 2 rad/s^2 swing pulse at 5-6 s",
                pulses=(SwingPulse(start=5.0, duration=1.0, alpha_acc=2.0, beta_acc=2.0),)),
        Scenario("3", "Case 3: spiral (2 sin t, 2 cos t, 0.5 t)", spiral, estimate_time=10.0),
        Scenario("noload", "Case 1 with no load attached", constant(hover),
                 params=PlantParams(m=0.0), target=hover),
    ]
    return {s.key: s for s in out}


SCENARIOS: dict[str, Scenario] = _build()


def scenario(key: str | int) -> Scenario:
    """The scenario named key ('1', '2', '2p', '3', 'noload'); ValueError for others."""
    try:
        return SCENARIOS[str(key)]
    except KeyError:
        raise ValueError(f"unknown case {key!r}; known: {', '.join(SCENARIOS)}") from None
