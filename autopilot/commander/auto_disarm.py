"""Auto-disarm on the ground: COM_DISARM_LAND s after landing, DISARM_PREFLIGHT_S after arming without a takeoff."""

from __future__ import annotations

from common.param_def import ParamDef, real_param

DISARM_PREFLIGHT_S = 10.0  #: s armed on the ground without taking off (PX4's COM_DISARM_PRFLT default)

PARAMS: tuple[ParamDef, ...] = (
    real_param("COM_DISARM_LAND", 2.0, -1.0, 20.0, "s", "Disarm this long after landing (-1: never)"),
)


class AutoDisarm:
    """The two ground timers (simulated s)."""

    def __init__(self) -> None:
        self._landed_at: float | None = None
        self._idle_since: float | None = None

    def reset(self) -> None:
        """Armed, or taking off: no timer runs."""
        self._landed_at = self._idle_since = None

    def landed(self, now: float) -> None:
        """Landing detected at now."""
        self._landed_at = now

    def check(self, now: float, land_delay: float) -> str | None:
        """Why to disarm at now (armed on the ground at idle), or None; land_delay s (< 0: never)."""
        if self._landed_at is not None and 0 <= land_delay <= now - self._landed_at:
            self._landed_at = None
            return "Disarmed: landed"
        if self._landed_at is None:
            if self._idle_since is None:
                self._idle_since = now
            elif now - self._idle_since >= DISARM_PREFLIGHT_S:
                self._idle_since = None
                return f"Disarmed: no takeoff within {DISARM_PREFLIGHT_S:g} s"
        return None
