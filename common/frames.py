"""Conversions between the internal frames (world ENU z-up, body FLU) and MAVLink's NED / FRD.

Internal: world x east, y north, z up; body x forward, y left, z up; Z-Y-X Euler angles
(phi, theta, psi) with R = Rz(psi) Ry(theta) Rx(phi). Wire: north, east, down; body forward,
right, down. So north = y, east = x, down = -z; roll_frd = phi, pitch_frd = -theta,
yaw_ned = pi/2 - psi; FRD body rates are (p, -q, -r).

Dual form (`common.numeric`): every conversion runs on floats and, through
`common.numeric.array_form("common.frames")`, on arrays over vehicles (`sitl.physics.batch`).
"""

from __future__ import annotations

from math import pi

from common.numeric import asin, atan2, clamp, cos, sin

DUAL_FORM = True

Vec3 = tuple[float, float, float]


def wrap_pi(a: float) -> float:
    """Angle wrapped to [-pi, pi), rad."""
    return (a + pi) % (2.0 * pi) - pi


def enu_to_ned(v: Vec3) -> Vec3:
    """World ENU vector (x east, y north, z up) to NED (north, east, down)."""
    return (v[1], v[0], -v[2])


def ned_to_enu(v: Vec3) -> Vec3:
    """NED vector (north, east, down) to world ENU (x east, y north, z up)."""
    return (v[1], v[0], -v[2])


def euler_to_frd(phi: float, theta: float, psi: float) -> Vec3:
    """Internal Z-Y-X Euler angles (FLU body in ENU) to MAVLink roll, pitch, yaw (FRD in NED), rad."""
    return (phi, -theta, wrap_pi(pi / 2.0 - psi))


def frd_to_euler(roll: float, pitch: float, yaw: float) -> Vec3:
    """MAVLink roll, pitch, yaw (FRD in NED) to internal (phi, theta, psi), rad."""
    return (roll, -pitch, wrap_pi(pi / 2.0 - yaw))


def rates_flu_to_frd(w: Vec3) -> Vec3:
    """Body rates about FLU axes to rates about FRD axes, rad/s."""
    return (w[0], -w[1], -w[2])


rates_frd_to_flu = rates_flu_to_frd  # the map is its own inverse


def thrust_direction(phi: float, theta: float, psi: float) -> Vec3:
    """Body z axis in the world frame, R e3, for Z-Y-X Euler angles."""
    cph, sph, cth, sth, cps, sps = cos(phi), sin(phi), cos(theta), sin(theta), cos(psi), sin(psi)
    return (cph * sth * cps + sph * sps, cph * sth * sps - sph * cps, cph * cth)


def euler_from_quaternion(qw: float, qx: float, qy: float, qz: float) -> Vec3:
    """Z-Y-X Euler angles (phi, theta, psi) of a unit quaternion (body to world), rad."""
    return (
        atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy)),
        asin(clamp(2.0 * (qw * qy - qz * qx), -1.0, 1.0)),
        atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)),
    )


def quaternion_from_euler(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of Z-Y-X Euler angles (body to world)."""
    cr, sr = cos(phi / 2.0), sin(phi / 2.0)
    cp, sp = cos(theta / 2.0), sin(theta / 2.0)
    cy, sy = cos(psi / 2.0), sin(psi / 2.0)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def body_rates_from_euler_rates(euler: Vec3, euler_rates: Vec3) -> Vec3:
    """Body FLU rates (p, q, r) from Z-Y-X Euler angles and their time derivatives, rad/s."""
    phi, theta, _ = euler
    dphi, dtheta, dpsi = euler_rates
    cph, sph, cth, sth = cos(phi), sin(phi), cos(theta), sin(theta)
    return (dphi - dpsi * sth, dtheta * cph + dpsi * sph * cth, -dtheta * sph + dpsi * cph * cth)


def euler_rates_from_body_rates(euler: Vec3, rates: Vec3) -> Vec3:
    """Z-Y-X Euler angle derivatives from body FLU rates (p, q, r), rad/s."""
    phi, theta, _ = euler
    p, q, r = rates
    cph, sph, cth = cos(phi), sin(phi), cos(theta)
    a = q * sph + r * cph
    return (p + a * sin(theta) / cth, q * cph - r * sph, a / cth)
