"""Offboard setpoints: SET_POSITION_TARGET_LOCAL_NED fields under type_mask -> an ENU Setpoint."""

from __future__ import annotations

import math

from autopilot.status import Setpoint
from common import frames
from common.link.channel import mavlink

IGNORE_POS = 0b111  #: POSITION_TARGET_TYPEMASK_X/Y/Z_IGNORE
IGNORE_VEL = 0b111 << 3
IGNORE_ACC = 0b111 << 6
FORCE_SET = 1 << 9
IGNORE_YAW = 1 << 10
IGNORE_YAW_RATE = 1 << 11
FRAMES = (mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_NED)


def _group(mask: int, bits: int, vals: tuple[float, float, float], name: str) -> tuple[float, float, float] | None:
    """A 3-vector group: None if all ignored; ValueError if partly ignored or not finite."""
    given = mask & bits
    if given == bits:
        return None
    if given:
        raise ValueError(f"{name} must be given for all three axes or none")
    if not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{name} not finite")
    return vals


def setpoint_from_local_ned(msg, yaw_now: float) -> Setpoint:
    """Decode SET_POSITION_TARGET_LOCAL_NED (LOCAL_NED; BODY_NED = velocity/acceleration axes turned by
    the current yaw yaw_now, rad ENU); ValueError says why a setpoint is refused."""
    mask, frame = msg.type_mask, msg.coordinate_frame
    if frame not in FRAMES:
        raise ValueError(f"frame {frame} not supported (use LOCAL_NED or BODY_NED)")
    if mask & FORCE_SET:
        raise ValueError("force setpoints not supported")
    pos = _group(mask, IGNORE_POS, (msg.x, msg.y, msg.z), "position")
    vel = _group(mask, IGNORE_VEL, (msg.vx, msg.vy, msg.vz), "velocity")
    acc = _group(mask, IGNORE_ACC, (msg.afx, msg.afy, msg.afz), "acceleration")
    yaw = None if mask & IGNORE_YAW else msg.yaw
    rate = None if mask & IGNORE_YAW_RATE else msg.yaw_rate
    for name, v in (("yaw", yaw), ("yaw rate", rate)):
        if v is not None and not math.isfinite(v):
            raise ValueError(f"{name} not finite")
    if pos is None and vel is None and acc is None and yaw is None and rate is None:
        raise ValueError("type_mask ignores everything")
    if frame == mavlink.MAV_FRAME_BODY_NED:
        if pos is not None:
            raise ValueError("BODY_NED takes velocity/acceleration only")
        vel, acc = (_turn(v, yaw_now) if v is not None else None for v in (vel, acc))
    return Setpoint(
        pos=frames.ned_to_enu(pos) if pos is not None else None,
        vel=frames.ned_to_enu(vel) if vel is not None else None,
        acc=frames.ned_to_enu(acc) if acc is not None else None,
        yaw=frames.wrap_pi(math.pi / 2.0 - yaw) if yaw is not None else None,
        yaw_rate=-rate if rate is not None else None,
    )


def _turn(v: tuple[float, float, float], psi: float) -> tuple[float, float, float]:
    """Body-heading FRD axes (forward, right, down) -> NED, at ENU yaw psi."""
    h = math.pi / 2.0 - psi  # NED heading
    c, s = math.cos(h), math.sin(h)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])
