"""Builders of the telemetry messages the autopilot streams (internal ENU/FLU -> MAVLink NED/FRD)."""

from __future__ import annotations

import math

from pymavlink.dialects.v20.common import MAVLink_message

from autopilot.commander import Commander
from autopilot.control.base import Measurement, Reference
from common import frames
from common.geo import Home, local_to_global
from common.link.channel import mavlink
from common.modes import Mode

M = mavlink
HEARTBEAT, SYS_STATUS, ATTITUDE, LOCAL_POSITION_NED = 0, 1, 30, 32
GLOBAL_POSITION_INT, AUTOPILOT_VERSION, HOME_POSITION = 33, 148, 242
EXTENDED_SYS_STATE, NAMED_VALUE_FLOAT, GPS_GLOBAL_ORIGIN, MISSION_CURRENT = 245, 251, 49, 42
POSITION_TARGET_LOCAL_NED = 85

#: default stream rates on each ground-station link, Hz of the autopilot's (simulated) clock
DEFAULT_RATES: dict[int, float] = {
    HEARTBEAT: 1.0,
    SYS_STATUS: 1.0,
    ATTITUDE: 20.0,
    LOCAL_POSITION_NED: 20.0,
    GLOBAL_POSITION_INT: 5.0,
    HOME_POSITION: 0.5,
    EXTENDED_SYS_STATE: 2.0,
    AUTOPILOT_VERSION: 0.2,
    NAMED_VALUE_FLOAT: 20.0,
    GPS_GLOBAL_ORIGIN: 0.0,
    MISSION_CURRENT: 1.0,
    POSITION_TARGET_LOCAL_NED: 10.0,
}
#: POSITION_TARGET_LOCAL_NED type_mask: position, velocity, acceleration and yaw all given; no yaw rate
TARGET_MASK = M.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
CAPABILITIES = (
    M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)
FLIGHT_SW_VERSION = (0 << 24) | (1 << 16) | (0 << 8) | 255  #: 0.1.0 release, PX4's encoding
_SENSORS = (
    M.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | M.MAV_SYS_STATUS_SENSOR_3D_MAG
    | M.MAV_SYS_STATUS_SENSOR_GPS
    | M.MAV_SYS_STATUS_AHRS
)
_CONTROL = (
    M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | M.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
)
_PREARM = M.MAV_SYS_STATUS_PREARM_CHECK
_FENCE = M.MAV_SYS_STATUS_GEOFENCE


def base_mode(mode: Mode, armed: bool) -> int:
    """HEARTBEAT base_mode flags for a mode, PX4 style."""
    flags = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED | M.MAV_MODE_FLAG_GUIDED_ENABLED
    if mode.is_auto:
        flags |= M.MAV_MODE_FLAG_AUTO_ENABLED
    if mode == Mode.POSCTL:
        flags |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    if armed:
        flags |= M.MAV_MODE_FLAG_SAFETY_ARMED
    return flags


def heartbeat(cmd: Commander) -> MAVLink_message:
    """HEARTBEAT: quadrotor, PX4 autopilot type, mode in PX4's custom_mode encoding."""
    status = M.MAV_STATE_BOOT if cmd.state is None else M.MAV_STATE_ACTIVE if cmd.armed else M.MAV_STATE_STANDBY
    return M.MAVLink_heartbeat_message(
        M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4, base_mode(cmd.mode, cmd.armed), cmd.mode.custom_mode, status, 3
    )


def sys_status(sensors_healthy: bool, prearm_ok: bool, fence_enabled: bool, fence_ok: bool) -> MAVLink_message:
    """SYS_STATUS: sensors present/enabled, their health, the pre-arm check bit and the geofence
    (present; enabled when a limit is set; healthy while not breached)."""
    present = _SENSORS | _CONTROL | _PREARM | _FENCE
    enabled = present & ~(0 if fence_enabled else _FENCE)
    health = (
        (_SENSORS if sensors_healthy else 0) | _CONTROL | (_PREARM if prearm_ok else 0) | (_FENCE if fence_ok else 0)
    )
    return M.MAVLink_sys_status_message(present, enabled, health, 0, 16800, -1, -1, 0, 0, 0, 0, 0, 0)


def attitude(meas: Measurement) -> MAVLink_message:
    """ATTITUDE (FRD body in NED)."""
    roll, pitch, yaw = frames.euler_to_frd(*meas.euler)
    p, q, r = frames.rates_flu_to_frd(meas.rates)
    return M.MAVLink_attitude_message(_ms(meas.t), roll, pitch, yaw, p, q, r)


def local_position_ned(meas: Measurement) -> MAVLink_message:
    """LOCAL_POSITION_NED (m, m/s)."""
    x, y, z = frames.enu_to_ned(meas.pos)
    vx, vy, vz = frames.enu_to_ned(meas.vel)
    return M.MAVLink_local_position_ned_message(_ms(meas.t), x, y, z, vx, vy, vz)


def position_target_local_ned(t: float, ref: Reference) -> MAVLink_message:
    """POSITION_TARGET_LOCAL_NED: the reference the controller tracks at t (s): m, m/s, m/s^2, yaw rad (NED)."""
    x, y, z = frames.enu_to_ned(ref.pos)
    vx, vy, vz = frames.enu_to_ned(ref.vel)
    ax, ay, az = frames.enu_to_ned(ref.acc)
    yaw = frames.euler_to_frd(0.0, 0.0, ref.yaw)[2]
    return M.MAVLink_position_target_local_ned_message(
        _ms(t), M.MAV_FRAME_LOCAL_NED, TARGET_MASK, x, y, z, vx, vy, vz, ax, ay, az, yaw, 0.0
    )


def global_position_int(meas: Measurement, origin: Home, home_z: float) -> MAVLink_message:
    """GLOBAL_POSITION_INT: lat/lon 1e7 deg, alt mm AMSL, relative_alt mm above home, cm/s NED, cdeg."""
    lat, lon, alt = local_to_global(*meas.pos, origin)
    vn, ve, vd = frames.enu_to_ned(meas.vel)
    hdg = round(math.degrees(frames.euler_to_frd(*meas.euler)[2])) % 360 * 100
    return M.MAVLink_global_position_int_message(
        _ms(meas.t),
        round(lat * 1e7),
        round(lon * 1e7),
        round(alt * 1000),
        round((meas.pos[2] - home_z) * 1000),
        _cm(vn),
        _cm(ve),
        _cm(vd),
        hdg,
    )


def home_position(home_enu: tuple[float, float, float], origin: Home, t: float) -> MAVLink_message:
    """HOME_POSITION: global and local (NED) home."""
    lat, lon, alt = local_to_global(*home_enu, origin)
    x, y, z = frames.enu_to_ned(home_enu)
    return M.MAVLink_home_position_message(
        round(lat * 1e7),
        round(lon * 1e7),
        round(alt * 1000),
        x,
        y,
        z,
        [1.0, 0.0, 0.0, 0.0],
        0.0,
        0.0,
        0.0,
        round(t * 1e6),
    )


def gps_global_origin(origin: Home, t: float) -> MAVLink_message:
    """GPS_GLOBAL_ORIGIN: the global position of the local frame's origin."""
    return M.MAVLink_gps_global_origin_message(
        round(origin.lat_deg * 1e7), round(origin.lon_deg * 1e7), round(origin.alt_m * 1000), round(t * 1e6)
    )


def extended_sys_state(landed: int) -> MAVLink_message:
    """EXTENDED_SYS_STATE: landed state (MAV_LANDED_STATE)."""
    return M.MAVLink_extended_sys_state_message(M.MAV_VTOL_STATE_UNDEFINED, int(landed))


def autopilot_version(sysid: int) -> MAVLink_message:
    """AUTOPILOT_VERSION with the MISSION_INT, COMMAND_INT, PARAM_ENCODE_BYTEWISE, SET_POSITION_TARGET_LOCAL_NED
    and MAVLINK2 capabilities."""
    return M.MAVLink_autopilot_version_message(
        CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, sysid
    )


def named_values(meas: Measurement, estimates: dict[str, float]) -> list[MAVLink_message]:
    """NAMED_VALUE_FLOAT SWING_A, SWING_B (rad, with a load sensor), EST_T (N), EST_L (m) (when estimated)."""
    ms, out = _ms(meas.t), []
    if meas.swing is not None:
        out.append(M.MAVLink_named_value_float_message(ms, b"SWING_A", meas.swing[0]))
        out.append(M.MAVLink_named_value_float_message(ms, b"SWING_B", meas.swing[1]))
    for name, key in ((b"EST_T", "cable_force"), (b"EST_L", "cable_length")):
        if key in estimates:
            out.append(M.MAVLink_named_value_float_message(ms, name, float(estimates[key])))
    return out


def _ms(t: float) -> int:
    return max(0, round(t * 1000.0))


def _cm(v: float) -> int:
    return max(-32768, min(32767, round(v * 100.0)))
