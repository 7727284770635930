"""Pure timing logic of the simulator: pacing simulated time on the wall clock, and lockstep bookkeeping.

All wall-clock instants come in as arguments (seconds on any monotonic clock); nothing here
reads a clock or sleeps.
"""

from __future__ import annotations


class Pacer:
    """When a simulated instant may be reached on the wall clock at a speed factor (None: at once)."""

    def __init__(self, speed: float | None, max_lag_s: float = 0.1) -> None:
        self.speed = speed
        self.max_lag_s = max_lag_s  #: if the simulation falls further behind, it re-anchors instead of bursting
        self._wall0 = 0.0
        self._sim0 = 0.0

    def anchor(self, wall_now: float, sim_t: float) -> None:
        """Pin simulated time sim_t (s) to the wall instant wall_now (s)."""
        self._wall0 = wall_now
        self._sim0 = sim_t

    def wait(self, wall_now: float, sim_t: float) -> float:
        """Seconds to wait before simulated time may reach sim_t (0: go now)."""
        if self.speed is None:
            return 0.0
        due = self._wall0 + (sim_t - self._sim0) / self.speed
        if wall_now - due > self.max_lag_s:
            self.anchor(wall_now, sim_t)
            return 0.0
        return max(0.0, due - wall_now)


class LockstepGate:
    """Which frame awaits its answer, and when to send it again (wall clock, s)."""

    def __init__(self, resend_after_s: float = 0.5) -> None:
        self.resend_after_s = resend_after_s
        self.pending_us: int | None = None  #: simulated time of the unanswered frame, us
        self._sent_at = 0.0
        self.resends = 0  #: frames sent again for want of an answer

    def sent(self, frame_us: int, wall_now: float) -> None:
        """Record that the frame of simulated time frame_us was sent at wall_now."""
        self.pending_us = frame_us
        self._sent_at = wall_now

    def answer(self, time_usec: int) -> bool:
        """Take an actuator message's echoed time; True when it answers the pending frame.

        Matched to the millisecond: an autopilot knows the frame's time from time_boot_ms only."""
        if self.pending_us is not None and time_usec // 1000 == self.pending_us // 1000:
            self.pending_us = None
            return True
        return False

    def time_to_resend(self, wall_now: float) -> float:
        """Seconds until the pending frame is due to be sent again (0: now)."""
        return max(0.0, self._sent_at + self.resend_after_s - wall_now)

    def resent(self, wall_now: float) -> None:
        """Record that the pending frame was sent again at wall_now."""
        self._sent_at = wall_now
        self.resends += 1
