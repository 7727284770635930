"""What the commander and the navigator share: the vehicle state, offboard setpoints and the MAVLink enums
they report in (world ENU, SI units)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from autopilot.control.base import Vec3


class Result(IntEnum):
    """MAV_RESULT values used in COMMAND_ACK."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4


class Landed(IntEnum):
    """MAV_LANDED_STATE values."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class Severity(IntEnum):
    """MAV_SEVERITY values used in STATUSTEXT."""

    CRITICAL = 2
    WARNING = 4
    NOTICE = 5
    INFO = 6


class VehicleState:
    """One simulator frame as the commander needs it (world ENU, SI); a new one each frame, never changed.
    A plain class, not a dataclass: compiled, its __init__ is native, where a dataclass's generated one is
    interpreted, every frame (equality and repr as a dataclass's)."""

    def __init__(self, t: float, pos: Vec3, vel: Vec3, euler: Vec3) -> None:
        self.t = t  #: s, simulated time
        self.pos = pos  #: m
        self.vel = vel  #: m/s
        self.euler = euler  #: (phi, theta, psi), rad

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, VehicleState):
            return NotImplemented
        return (self.t, self.pos, self.vel, self.euler) == (other.t, other.pos, other.vel, other.euler)

    def __repr__(self) -> str:
        return f"VehicleState(t={self.t!r}, pos={self.pos!r}, vel={self.vel!r}, euler={self.euler!r})"


@dataclass(frozen=True, slots=True)
class Setpoint:
    """An offboard setpoint, world ENU; None fields are not given."""

    pos: Vec3 | None = None  #: m
    vel: Vec3 | None = None  #: m/s
    acc: Vec3 | None = None  #: m/s^2
    yaw: float | None = None  #: rad
    yaw_rate: float | None = None  #: rad/s
