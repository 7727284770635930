"""Offboard reference trajectories: position, velocity and acceleration at time t (world ENU, SI), pure.

`spiral` with its defaults is the paper's case 3 reference, (2 sin t, 2 cos t, 0.5 t).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from math import cos, sin

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class TrajectoryPoint:
    """A reference point, world ENU: position m, velocity m/s, acceleration m/s^2."""

    pos: Vec3
    vel: Vec3
    acc: Vec3


@dataclass(frozen=True, slots=True)
class Shape:
    """Where and how big: centre (x east, y north) m, start height z0 m, radius m, rate rad/s, climb m/s."""

    center: tuple[float, float] = (0.0, 0.0)
    z0: float = 0.0
    radius: float = 2.0
    omega: float = 1.0
    climb: float = 0.0


def spiral(t: float, s: Shape) -> TrajectoryPoint:
    """Climbing helix (cx + r sin wt, cy + r cos wt, z0 + climb t); the paper's case 3 with r=2, w=1, climb=0.5."""
    r, w = s.radius, s.omega
    sn, cs = sin(w * t), cos(w * t)
    return TrajectoryPoint(
        (s.center[0] + r * sn, s.center[1] + r * cs, s.z0 + s.climb * t),
        (r * w * cs, -r * w * sn, s.climb),
        (-r * w * w * sn, -r * w * w * cs, 0.0),
    )


def circle(t: float, s: Shape) -> TrajectoryPoint:
    """Level circle (cx + r cos wt, cy + r sin wt, z0 + climb t), counter-clockwise seen from above."""
    r, w = s.radius, s.omega
    sn, cs = sin(w * t), cos(w * t)
    return TrajectoryPoint(
        (s.center[0] + r * cs, s.center[1] + r * sn, s.z0 + s.climb * t),
        (-r * w * sn, r * w * cs, s.climb),
        (-r * w * w * cs, -r * w * w * sn, 0.0),
    )


def figure8(t: float, s: Shape) -> TrajectoryPoint:
    """Figure eight (cx + r sin wt, cy + r/2 sin 2wt, z0 + climb t) through the centre."""
    r, w = s.radius, s.omega
    s1, c1, s2, c2 = sin(w * t), cos(w * t), sin(2 * w * t), cos(2 * w * t)
    return TrajectoryPoint(
        (s.center[0] + r * s1, s.center[1] + 0.5 * r * s2, s.z0 + s.climb * t),
        (r * w * c1, r * w * c2, s.climb),
        (-r * w * w * s1, -2.0 * r * w * w * s2, 0.0),
    )


TRAJECTORIES: dict[str, Callable[[float, Shape], TrajectoryPoint]] = {
    "spiral": spiral,
    "circle": circle,
    "figure8": figure8,
}
