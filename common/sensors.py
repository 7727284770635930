"""What the vehicle's sensors report to the flight controller, in the internal frames.

World x east, y north, z up (ENU); body x forward, y left, z up (FLU); Z-Y-X Euler angles.
"""

from __future__ import annotations

from dataclasses import dataclass

Vec3 = tuple[float, float, float]


@dataclass(slots=True)
class Measurement:
    """What the autopilot's sensors give, world ENU / body FLU, SI units."""

    t: float  #: s
    pos: Vec3  #: quadrotor position, m
    vel: Vec3  #: quadrotor velocity, m/s
    euler: Vec3  #: (phi, theta, psi), rad
    rates: Vec3  #: body angular rates (p, q, r) about FLU axes, rad/s (a gyro's reading)
    swing: tuple[float, float] | None  #: cable angles (alpha, beta), rad; None without a load sensor
