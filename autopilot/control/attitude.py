"""Desired attitude from a wanted thrust direction (paper Eq. 50 / 60)."""
from __future__ import annotations

import math

from common.airframe import Airframe


def tilt_from_direction(vx: float, vy: float, psi: float, max_tilt: float) -> tuple[float, float]:
    """Desired (phi_d, theta_d), rad, that point thrust along world (vx, vy, .) at the current yaw psi.

    psi must be the measured yaw, not the yaw reference: with the reference, a yaw error
    rotates the thrust about z by that error, and beyond 90 deg the position loop pushes
    away from the target (the vehicle diverged on a yaw step of 3 rad with a position step).

    (vx, vy) are the wanted horizontal components of R e3 (world ENU); their norm is first
    limited to sin(max_tilt) so that the commanded tilt never exceeds max_tilt.
    """
    lim = math.sin(max_tilt)
    n = math.hypot(vx, vy)
    if n > lim:
        vx, vy = vx * lim / n, vy * lim / n
    sps, cps = math.sin(psi), math.cos(psi)
    phi_d = math.asin(vx * sps - vy * cps)
    st = (vx * cps + vy * sps) / math.cos(phi_d)
    st = st if st < 1.0 else 1.0  # clamps as conditionals: equal to min/max, faster
    return phi_d, math.asin(st if st > -1.0 else -1.0)


def torque_limits(airframe: Airframe, frac_rp: float, frac_yaw: float) -> tuple[float, float]:
    """Roll/pitch and yaw torque limits (N m): fractions of what the four rotors can give about
    each axis from half thrust (differential c_T w_max^2 / 2 per rotor), quad X of arm d."""
    f_half = 0.5 * airframe.c_T * airframe.w_max ** 2
    arm = airframe.d * math.sqrt(0.5)
    return frac_rp * 4.0 * arm * f_half, frac_yaw * 4.0 * (airframe.c_M / airframe.c_T) * f_half


def clip_torque(tau_x: float, tau_y: float, tau_z: float, rp_max: float, yaw_max: float) -> tuple[float, float, float]:
    """Torques (N m) clipped to the roll/pitch and yaw limits, body FLU."""
    # conditionals equal to min(max(tau, -limit), limit), several times faster than the builtins
    tau_x = -rp_max if -rp_max > tau_x else tau_x
    tau_y = -rp_max if -rp_max > tau_y else tau_y
    tau_z = -yaw_max if -yaw_max > tau_z else tau_z
    return (rp_max if rp_max < tau_x else tau_x, rp_max if rp_max < tau_y else tau_y,
            yaw_max if yaw_max < tau_z else tau_z)
