"""X-frame rotor allocation (paper Eq. 16) in PX4's quad-X numbering.

Rotors: 1 front-right (CCW), 2 rear-left (CCW), 3 front-left (CW), 4 rear-right (CW), at
(+-a, +-a) in body FLU with a = d sqrt(2)/2. Rotor i makes thrust F_i = c_T w_i^2 along body z
and reaction torque -+c_M w_i^2 about body z (a CCW rotor pushes the body clockwise).
"""

from __future__ import annotations

from collections.abc import Sequence
from math import sqrt

from common.airframe import Airframe

Vec3 = tuple[float, float, float]
Speeds = tuple[float, float, float, float]

_SQRT_HALF = sqrt(0.5)


def wrench_from_rotors(p: Airframe, w: Sequence[float]) -> tuple[float, Vec3]:
    """Collective thrust (N) and body FLU torques (N m) of four rotor speeds (rad/s)."""
    w1, w2, w3, w4 = w
    c_T = p.c_T
    f1, f2, f3, f4 = c_T * w1 * w1, c_T * w2 * w2, c_T * w3 * w3, c_T * w4 * w4
    a = p.d * _SQRT_HALF
    km = p.c_M / p.c_T
    return f1 + f2 + f3 + f4, (a * (-f1 + f2 + f3 - f4), a * (-f1 + f2 - f3 + f4), km * (-f1 - f2 + f3 + f4))


def rotors_from_wrench(p: Airframe, thrust: float, torque: Vec3) -> Speeds:
    """Rotor speeds (rad/s, clamped to [0, w_max]) that give a thrust (N) and body torques (N m)."""
    a = p.d * _SQRT_HALF
    b, c, e = torque[0] / a, torque[1] / a, torque[2] * p.c_T / p.c_M
    k, w_max = 0.25 / p.c_T, p.w_max
    f1, f2, f3, f4 = thrust - b - c - e, thrust + b + c - e, thrust + b - c + e, thrust - b + c + e
    w1 = sqrt(f1 * k) if f1 > 0.0 else 0.0
    w2 = sqrt(f2 * k) if f2 > 0.0 else 0.0
    w3 = sqrt(f3 * k) if f3 > 0.0 else 0.0
    w4 = sqrt(f4 * k) if f4 > 0.0 else 0.0
    return (
        w1 if w1 < w_max else w_max,
        w2 if w2 < w_max else w_max,
        w3 if w3 < w_max else w_max,
        w4 if w4 < w_max else w_max,
    )
