"""Land detection (and the takeoff's leaving the ground): pure, on simulated time (s), world ENU (m)."""

from __future__ import annotations

from autopilot.control.base import Vec3
from autopilot.status import VehicleState

LAND_DETECT_TIME = 1.0  #: s the landed conditions must hold
LAND_VZ_MAX = 0.1  #: m/s, |vertical speed| below this: not descending
LAND_REF_BELOW = 0.4  #: m, the reference this far below the vehicle: it wants down and can't go
LAND_NEAR_HOME = 0.5  #: m above home height (when home is on the ground): only there can it be landed
TAKEOFF_RISE = 0.3  #: m above the takeoff point: in the air


class LandDetector:
    """Landed: not descending while the reference is well below, for LAND_DETECT_TIME, near home height."""

    def __init__(self) -> None:
        self._since: float | None = None
        self._takeoff_z = 0.0

    def reset(self) -> None:
        """A descent started: time the conditions afresh."""
        self._since = None

    def update(self, now: float, s: VehicleState, ref_z: float, home: Vec3, home_on_ground: bool) -> bool:
        """Whether the vehicle has landed at now (s): s the frame, ref_z the reference height (m)."""
        near_ground = not home_on_ground or s.pos[2] < home[2] + LAND_NEAR_HOME
        if near_ground and abs(s.vel[2]) < LAND_VZ_MAX and ref_z < s.pos[2] - LAND_REF_BELOW:
            if self._since is None:
                self._since = now
            return now - self._since >= LAND_DETECT_TIME
        self._since = None
        return False

    def took_off(self, z: float) -> None:
        """A takeoff from the ground started at height z (m)."""
        self._takeoff_z = z

    def left_ground(self, z: float) -> bool:
        """Whether height z (m) is TAKEOFF_RISE above where the takeoff started."""
        return z - self._takeoff_z > TAKEOFF_RISE
