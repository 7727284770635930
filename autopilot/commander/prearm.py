"""Pre-arm checks: why arming would be denied now, as a named failure (pure)."""

from __future__ import annotations

import math
from enum import IntEnum

from autopilot.status import VehicleState

SIM_TIMEOUT_S = 0.5  #: s of wall time: older simulator data is not fresh
ARM_MAX_TILT = 0.35  #: rad, level enough to arm
ARM_MAX_SPEED = 0.2  #: m/s, at rest enough to arm (and to count as on the ground when arming)


class PrearmFailure(IntEnum):
    """A failed pre-arm check."""

    NO_FRESH_DATA = 1
    STATE_NOT_FINITE = 2
    NOT_LEVEL = 3
    NOT_AT_REST = 4
    OFFBOARD_WITHOUT_SETPOINTS = 5


PREARM_TEXT: dict[PrearmFailure, str] = {
    PrearmFailure.NO_FRESH_DATA: "no fresh simulator data",
    PrearmFailure.STATE_NOT_FINITE: "state not finite",
    PrearmFailure.NOT_LEVEL: "not level",
    PrearmFailure.NOT_AT_REST: "not at rest (not on the ground)",
    PrearmFailure.OFFBOARD_WITHOUT_SETPOINTS: "offboard mode without setpoints",
}


def speed(s: VehicleState) -> float:
    """|velocity| (m/s)."""
    v = s.vel
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def at_rest(s: VehicleState) -> bool:
    """Slow enough to arm, and to take the position as home on the ground."""
    return speed(s) <= ARM_MAX_SPEED


def prearm_failure(s: VehicleState | None, data_age: float, offboard_without_setpoints: bool) -> PrearmFailure | None:
    """The first failed check, or None: s the last frame, data_age its wall-clock age (s)."""
    if s is None or data_age > SIM_TIMEOUT_S:
        return PrearmFailure.NO_FRESH_DATA
    if not all(math.isfinite(v) for v in (*s.pos, *s.vel, *s.euler)):
        return PrearmFailure.STATE_NOT_FINITE
    if math.hypot(s.euler[0], s.euler[1]) > ARM_MAX_TILT:
        return PrearmFailure.NOT_LEVEL
    if speed(s) > ARM_MAX_SPEED:
        return PrearmFailure.NOT_AT_REST
    if offboard_without_setpoints:
        return PrearmFailure.OFFBOARD_WITHOUT_SETPOINTS
    return None
