"""X-frame rotor allocation (paper Eq. 16) in PX4's quad-X numbering.

Rotors: 1 front-right (CCW), 2 rear-left (CCW), 3 front-left (CW), 4 rear-right (CW), at
(+-a, +-a) in body FLU with a = d sqrt(2)/2. Rotor i makes thrust F_i = c_T w_i^2 along body z
and reaction torque -+c_M w_i^2 about body z (a CCW rotor pushes the body clockwise).

Dual form (`common.numeric`): the mixer runs on floats (the vehicle, the simulator) and,
through `common.numeric.array_form("common.allocation")`, on arrays over vehicles
(`sitl.physics.batch`), where `p` is any object with the fields used (arrays (N,)).
"""

from __future__ import annotations

from collections.abc import Sequence
from math import sqrt
from typing import Final

from common.airframe import Airframe
from common.numeric import maximum, minimum
from common.numeric import sqrt as nsqrt

DUAL_FORM = True

Vec3 = tuple[float, float, float]
Speeds = tuple[float, float, float, float]

_SQRT_HALF: Final = sqrt(0.5)


def wrench_from_rotors(p: Airframe, w: Sequence[float]) -> tuple[float, Vec3]:
    """Collective thrust (N) and body FLU torques (N m) of four rotor speeds (rad/s), PX4 quad-X order."""
    w1, w2, w3, w4 = w
    c_T = p.c_T
    f1, f2, f3, f4 = c_T * w1 * w1, c_T * w2 * w2, c_T * w3 * w3, c_T * w4 * w4
    a = p.d * _SQRT_HALF
    km = p.c_M / c_T
    return f1 + f2 + f3 + f4, (a * (-f1 + f2 + f3 - f4), a * (-f1 + f2 - f3 + f4), km * (-f1 - f2 + f3 + f4))


def rotors_from_wrench(p: Airframe, thrust: float, torque: Vec3) -> Speeds:
    """Rotor speeds (rad/s, PX4 quad-X order, clamped to [0, w_max]) that give a thrust (N) along
    body z and body FLU torques (N m)."""
    a, c_T = p.d * _SQRT_HALF, p.c_T  # each field read once (an Airframe's are Python attributes)
    b, c, e = torque[0] / a, torque[1] / a, torque[2] * c_T / p.c_M
    k, w_max = 0.25 / c_T, p.w_max
    f1, f2, f3, f4 = thrust - b - c - e, thrust + b + c - e, thrust + b - c + e, thrust - b + c + e
    # a rotor asked for a negative force stops: sqrt(max(f k, 0)), then at most w_max
    return (
        minimum(nsqrt(maximum(f1 * k, 0.0)), w_max),
        minimum(nsqrt(maximum(f2 * k, 0.0)), w_max),
        minimum(nsqrt(maximum(f3 * k, 0.0)), w_max),
        minimum(nsqrt(maximum(f4 * k, 0.0)), w_max),
    )
