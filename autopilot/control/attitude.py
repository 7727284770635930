"""Desired attitude from a wanted thrust direction (paper Eq. 50 / 60)."""
from __future__ import annotations

import math


def tilt_from_direction(vx: float, vy: float, psi_d: float, max_tilt: float) -> tuple[float, float]:
    """Desired (phi_d, theta_d), rad, that point thrust along world (vx, vy, .) at yaw psi_d.

    (vx, vy) are the wanted horizontal components of R e3 (world ENU); their norm is first
    limited to sin(max_tilt) so that the commanded tilt never exceeds max_tilt.
    """
    lim = math.sin(max_tilt)
    n = math.hypot(vx, vy)
    if n > lim:
        vx, vy = vx * lim / n, vy * lim / n
    sps, cps = math.sin(psi_d), math.cos(psi_d)
    phi_d = math.asin(vx * sps - vy * cps)
    theta_d = math.asin(max(-1.0, min(1.0, (vx * cps + vy * sps) / math.cos(phi_d))))
    return phi_d, theta_d
