"""Rotor speed commands from HIL_ACTUATOR_CONTROLS, with the disarm and stale-command cut-offs (pure)."""

from __future__ import annotations

import math
from collections.abc import Sequence

SAFETY_ARMED = 128  #: MAV_MODE_FLAG_SAFETY_ARMED
STOPPED = (0.0, 0.0, 0.0, 0.0)


class MotorInput:
    """Latest rotor commands (rad/s, PX4 quad-X order) and whether they still hold at a simulated time."""

    def __init__(self, w_max: float, timeout_s: float = 0.5) -> None:
        self.w_max = w_max  #: rad/s; controls[i] = 1 means w_max
        self.timeout_s = timeout_s  #: commands older than this (simulated s) stop the motors
        self.armed = False
        self._speeds = STOPPED
        self._at = -math.inf  #: simulated time of the last accepted command, s

    def apply(self, controls: Sequence[float], mode: int, sim_t: float) -> str | None:
        """Take one HIL_ACTUATOR_CONTROLS at simulated time sim_t (s); None if accepted, else why not."""
        return self.command(controls[0], controls[1], controls[2], controls[3], mode, sim_t)

    def command(self, c0: float, c1: float, c2: float, c3: float, mode: int, sim_t: float) -> str | None:
        """`apply` of the four rotor controls c0..c3 (PX4 quad-X order, 1 = w_max)."""
        if not math.isfinite(c0 + c1 + c2 + c3):  # float32 values: the sum is finite iff each one is
            return "non-finite rotor command ignored"
        w = self.w_max
        self._speeds = (
            w * (0.0 if c0 < 0.0 else 1.0 if c0 > 1.0 else c0),
            w * (0.0 if c1 < 0.0 else 1.0 if c1 > 1.0 else c1),
            w * (0.0 if c2 < 0.0 else 1.0 if c2 > 1.0 else c2),
            w * (0.0 if c3 < 0.0 else 1.0 if c3 > 1.0 else c3),
        )
        self.armed = bool(mode & SAFETY_ARMED)
        self._at = sim_t
        return None

    def speeds(self, sim_t: float) -> tuple[float, float, float, float]:
        """Rotor speed commands to apply at simulated time sim_t (s), rad/s: zero when disarmed or stale."""
        if not self.armed or sim_t - self._at > self.timeout_s:
            return STOPPED
        return self._speeds

    def stale(self, sim_t: float) -> bool:
        """True when no command has arrived for more than the timeout at simulated time sim_t (s)."""
        return sim_t - self._at > self.timeout_s
