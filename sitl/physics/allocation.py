"""X-frame rotor allocation (paper Eq. 16) in PX4's quad-X numbering.

Rotors: 1 front-right (CCW), 2 rear-left (CCW), 3 front-left (CW), 4 rear-right (CW), at
(+-a, +-a) in body FLU with a = d sqrt(2)/2. Rotor i makes thrust F_i = c_T w_i^2 along body z
and reaction torque -+c_M w_i^2 about body z (a CCW rotor pushes the body clockwise).
"""
from __future__ import annotations

from math import sqrt
from typing import Sequence

from sitl.physics.params import PlantParams

Vec3 = tuple[float, float, float]
Speeds = tuple[float, float, float, float]

#: spin direction of each rotor about body +z (+1 CCW seen from above)
SPIN = (1.0, 1.0, -1.0, -1.0)


def wrench_from_rotors(p: PlantParams, w: Sequence[float]) -> tuple[float, Vec3]:
    """Collective thrust (N) and body FLU torques (N m) of four rotor speeds (rad/s)."""
    f1, f2, f3, f4 = (p.c_T * wi * wi for wi in w)
    a = p.d * sqrt(0.5)
    km = p.c_M / p.c_T
    return f1 + f2 + f3 + f4, (a * (-f1 + f2 + f3 - f4), a * (-f1 + f2 - f3 + f4), km * (-f1 - f2 + f3 + f4))


def rotors_from_wrench(p: PlantParams, thrust: float, torque: Vec3) -> Speeds:
    """Rotor speeds (rad/s, clamped to [0, w_max]) that give a thrust (N) and body torques (N m)."""
    a = p.d * sqrt(0.5)
    b, c, e = torque[0] / a, torque[1] / a, torque[2] * p.c_T / p.c_M
    forces = (thrust - b - c - e, thrust + b + c - e, thrust + b - c + e, thrust - b + c + e)
    w_max, k = p.w_max, 0.25 / p.c_T
    out = []
    for f in forces:
        w = sqrt(f * k) if f > 0.0 else 0.0
        out.append(w if w < w_max else w_max)
    return (out[0], out[1], out[2], out[3])


def rotor_momentum_speed(w: Sequence[float]) -> float:
    """Signed sum of rotor speeds by spin direction, Omega (rad/s), for the gyroscopic torque."""
    return w[0] + w[1] - w[2] - w[3]
