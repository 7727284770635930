"""Desired attitude from a wanted thrust direction (paper Eq. 50 / 60), torque limits.

Dual form (`common.numeric`): the same functions run on floats and on arrays over vehicles.
"""

from __future__ import annotations

import math

from common.airframe import Airframe
from common.numeric import anywhere, asin, clamp, cos, hypot, safe_div, select, sin

DUAL_FORM = True


def tilt_from_direction(vx: float, vy: float, psi: float, sin_max_tilt: float) -> tuple[float, float]:
    """Desired (phi_d, theta_d), rad, that point thrust along world (vx, vy, .) at the current yaw psi.

    psi must be the measured yaw, not the yaw reference: with the reference, a yaw error
    rotates the thrust about z by that error, and beyond 90 deg the position loop pushes
    away from the target (the vehicle diverged on a yaw step of 3 rad with a position step).

    (vx, vy) are the wanted horizontal components of R e3 (world ENU); their norm is first
    limited to sin_max_tilt = sin(max tilt) so that the commanded tilt never exceeds it.
    """
    return tilt_toward(vx, vy, sin(psi), cos(psi), sin_max_tilt)


def tilt_toward(vx: float, vy: float, sps: float, cps: float, sin_max_tilt: float) -> tuple[float, float]:
    """`tilt_from_direction` given sin(psi) and cos(psi) of the measured yaw (a caller that has them)."""
    lim = sin_max_tilt
    n = hypot(vx, vy)
    over = n > lim
    if anywhere(over):  # (vx, vy) limited where its norm is over the limit, as it is elsewhere
        vx, vy = select(over, safe_div(vx * lim, n), vx), select(over, safe_div(vy * lim, n), vy)
    phi_d = asin(vx * sps - vy * cps)
    return phi_d, asin(clamp((vx * cps + vy * sps) / cos(phi_d), -1.0, 1.0))


def torque_limits(airframe: Airframe, frac_rp: float, frac_yaw: float) -> tuple[float, float]:
    """Roll/pitch and yaw torque limits (N m): fractions of what the four rotors can give about
    each axis from half thrust (differential c_T w_max^2 / 2 per rotor), quad X of arm d."""
    f_half = 0.5 * airframe.c_T * airframe.w_max**2
    arm = airframe.d * math.sqrt(0.5)
    return frac_rp * 4.0 * arm * f_half, frac_yaw * 4.0 * (airframe.c_M / airframe.c_T) * f_half


def clip_torque(tau_x: float, tau_y: float, tau_z: float, rp_max: float, yaw_max: float) -> tuple[float, float, float]:
    """Torques (N m) clipped to the roll/pitch and yaw limits, body FLU."""
    return clamp(tau_x, -rp_max, rp_max), clamp(tau_y, -rp_max, rp_max), clamp(tau_z, -yaw_max, yaw_max)
