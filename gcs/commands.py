"""A command awaiting its COMMAND_ACK, re-sent on timeout with a rising confirmation (pure; wall clock s)."""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

_IN_PROGRESS = mavlink.MAV_RESULT_IN_PROGRESS


def result_name(result: int) -> str:
    """MAV_RESULT name without its prefix, e.g. 'ACCEPTED', 'DENIED'."""
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name.removeprefix("MAV_RESULT_") if entry is not None else str(result)


def command_name(command: int) -> str:
    """MAV_CMD name without its prefix, e.g. 'COMPONENT_ARM_DISARM'."""
    entry = mavlink.enums["MAV_CMD"].get(command)
    return entry.name.removeprefix("MAV_CMD_") if entry is not None else str(command)


class CommandTimeout(Exception):
    """No COMMAND_ACK after all retries."""


class PendingCommand:
    """One COMMAND_LONG / COMMAND_INT in flight: when to send it again and what the answer was."""

    def __init__(self, command: int, now: float, timeout_s: float = 1.0, retries: int = 3) -> None:
        self.command = command
        self.timeout_s = timeout_s  #: wait for an ACK before each re-send, s
        self.retries = retries  #: re-sends after the first attempt
        self.attempts = 1
        self.result: int | None = None
        self.result_param2 = 0  #: progress or extra reason from the ACK
        self._sent_at = now

    def on_ack(self, command: int, result: int, result_param2: int, now: float) -> bool:
        """Take a COMMAND_ACK; True when it is this command's final answer (IN_PROGRESS only restarts the wait)."""
        if command != self.command:
            return False
        self.result_param2 = result_param2
        if result == _IN_PROGRESS:
            self._sent_at = now
            return False
        self.result = result
        return True

    @property
    def confirmation(self) -> int:
        """The confirmation field for the current attempt (0 first, then 1, 2, ...)."""
        return min(255, self.attempts - 1)

    def resend_due(self, now: float) -> bool:
        """True when the wait for this attempt is over and a retry remains."""
        return now - self._sent_at >= self.timeout_s and self.attempts <= self.retries

    def expired(self, now: float) -> bool:
        """True when the last attempt went unanswered."""
        return now - self._sent_at >= self.timeout_s and self.attempts > self.retries

    def resent(self, now: float) -> None:
        """Record another attempt at now."""
        self.attempts += 1
        self._sent_at = now
