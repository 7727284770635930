"""What the ground station knows about the vehicle, updated from received MAVLink messages (pure)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from common.modes import mode_from_custom

Vec3 = tuple[float, float, float]
_NAN3 = (math.nan, math.nan, math.nan)

LANDED_STATES = {
    mavlink.MAV_LANDED_STATE_UNDEFINED: "UNDEFINED",
    mavlink.MAV_LANDED_STATE_ON_GROUND: "ON_GROUND",
    mavlink.MAV_LANDED_STATE_IN_AIR: "IN_AIR",
    mavlink.MAV_LANDED_STATE_TAKEOFF: "TAKEOFF",
    mavlink.MAV_LANDED_STATE_LANDING: "LANDING",
}


def mode_name(custom_mode: int) -> str:
    """PX4 display name of a HEARTBEAT custom_mode word, or its hex value when unknown."""
    mode = mode_from_custom(custom_mode)
    return mode.label if mode is not None else f"0x{custom_mode:08x}"


@dataclass
class Telemetry:
    """Latest vehicle state as seen on the wire: NED / FRD, SI units, vehicle time in s."""

    time_boot: float = math.nan  #: latest time_boot_ms of the vehicle, s
    heartbeats: int = 0
    armed: bool = False
    custom_mode: int = 0
    mode: str = ""  #: PX4 display name, e.g. 'AUTO.LOITER'
    system_status: int = 0
    landed_state: str = "UNDEFINED"
    position: Vec3 = _NAN3  #: local NED, m
    velocity: Vec3 = _NAN3  #: local NED, m/s
    attitude: Vec3 = _NAN3  #: roll, pitch, yaw (FRD in NED), rad
    rates: Vec3 = _NAN3  #: FRD body rates, rad/s
    global_position: Vec3 = _NAN3  #: lat deg, lon deg, alt m AMSL
    relative_alt: float = math.nan  #: m above home
    home_global: Vec3 | None = None  #: lat deg, lon deg, alt m AMSL
    home_local: Vec3 | None = None  #: NED, m
    named: dict[str, float] = field(default_factory=dict)  #: NAMED_VALUE_FLOAT by name (SWING_A, EST_T, ...)
    sensors_health: int = 0
    statustexts: list[tuple[int, str]] = field(default_factory=list)  #: (severity, text), oldest first
    counts: dict[str, int] = field(default_factory=dict)  #: messages received, by type

    def update(self, msg) -> None:
        """Fold one received pymavlink message into the state."""
        kind = msg.get_type()
        self.counts[kind] = self.counts.get(kind, 0) + 1
        handler = _HANDLERS.get(kind)
        if handler is not None:
            handler(self, msg)
        boot_ms = getattr(msg, "time_boot_ms", None)
        if boot_ms is not None:
            self.time_boot = boot_ms * 1e-3

    @property
    def altitude(self) -> float:
        """Height above the local origin, m (-down)."""
        return -self.position[2]

    @property
    def height_above_home(self) -> float:
        """Height above home, m (above the local origin while home is unknown)."""
        return -(self.position[2] - (self.home_local[2] if self.home_local is not None else 0.0))


def _heartbeat(t: Telemetry, msg) -> None:
    if msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
        return  # not an autopilot (another GCS, a simulator)
    t.heartbeats += 1
    t.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    t.custom_mode = msg.custom_mode
    t.mode = mode_name(msg.custom_mode)
    t.system_status = msg.system_status


def _local_position(t: Telemetry, msg) -> None:
    t.position = (msg.x, msg.y, msg.z)
    t.velocity = (msg.vx, msg.vy, msg.vz)


def _attitude(t: Telemetry, msg) -> None:
    t.attitude = (msg.roll, msg.pitch, msg.yaw)
    t.rates = (msg.rollspeed, msg.pitchspeed, msg.yawspeed)


def _global_position(t: Telemetry, msg) -> None:
    t.global_position = (msg.lat * 1e-7, msg.lon * 1e-7, msg.alt * 1e-3)
    t.relative_alt = msg.relative_alt * 1e-3


def _home(t: Telemetry, msg) -> None:
    t.home_global = (msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3)
    t.home_local = (msg.x, msg.y, msg.z)


def _extended_sys_state(t: Telemetry, msg) -> None:
    t.landed_state = LANDED_STATES.get(msg.landed_state, str(msg.landed_state))


def _named_value_float(t: Telemetry, msg) -> None:
    name = msg.name.decode(errors="replace") if isinstance(msg.name, bytes) else msg.name
    t.named[name.rstrip("\x00")] = msg.value


def _sys_status(t: Telemetry, msg) -> None:
    t.sensors_health = msg.onboard_control_sensors_health


def _statustext(t: Telemetry, msg) -> None:
    t.statustexts.append((msg.severity, msg.text))
    del t.statustexts[:-100]


_HANDLERS = {
    "HEARTBEAT": _heartbeat,
    "LOCAL_POSITION_NED": _local_position,
    "ATTITUDE": _attitude,
    "GLOBAL_POSITION_INT": _global_position,
    "HOME_POSITION": _home,
    "EXTENDED_SYS_STATE": _extended_sys_state,
    "NAMED_VALUE_FLOAT": _named_value_float,
    "SYS_STATUS": _sys_status,
    "STATUSTEXT": _statustext,
}
