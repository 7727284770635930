"""The simulator link's content: sensor frames in (NED/FRD -> ENU/FLU), rotor commands out."""
from __future__ import annotations

from autopilot.control.base import Measurement
from autopilot.link.channel import MavChannel, mavlink
from sitl.physics import frames

SAFETY_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_ATTITUDE = mavlink.MAVLINK_MSG_ID_ATTITUDE
_NAMED_VALUE_FLOAT = mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT
_LOCAL_POSITION_NED = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED


class FrameAssembler:
    """Collects a frame's messages; LOCAL_POSITION_NED completes it into a Measurement."""

    def __init__(self) -> None:
        self._euler = (0.0, 0.0, 0.0)
        self._rates = (0.0, 0.0, 0.0)
        self._swing_a: float | None = None
        self._swing_b: float | None = None

    def measurements(self, msgs: list) -> list[Measurement]:
        """Take one datagram's messages; the Measurements of the frames they complete (one, normally)."""
        out = []
        for msg in msgs:
            kind = msg.id
            if kind == _ATTITUDE:
                self._euler = frames.frd_to_euler(msg.roll, msg.pitch, msg.yaw)
                self._rates = frames.rates_frd_to_flu((msg.rollspeed, msg.pitchspeed, msg.yawspeed))
            elif kind == _NAMED_VALUE_FLOAT:
                name = msg.name
                if name == "SWING_A":
                    self._swing_a = msg.value
                elif name == "SWING_B":
                    self._swing_b = msg.value  # CABLE_L / CABLE_T are ground truth: not for the autopilot
            elif kind == _LOCAL_POSITION_NED:
                a, b = self._swing_a, self._swing_b
                self._swing_a = self._swing_b = None
                out.append(Measurement(
                    t=msg.time_boot_ms * 1e-3,
                    pos=frames.ned_to_enu((msg.x, msg.y, msg.z)),
                    vel=frames.ned_to_enu((msg.vx, msg.vy, msg.vz)),
                    euler=self._euler,
                    rates=self._rates,
                    swing=(a, b) if a is not None and b is not None else None,
                ))
        return out


_HIL_ACTUATOR_CONTROLS = mavlink.MAVLink_hil_actuator_controls_message
_UNUSED = (0.0,) * 12


def actuator_packet(channel: MavChannel, time_usec: int, controls: tuple[float, float, float, float],
                    armed: bool) -> bytes:
    """HIL_ACTUATOR_CONTROLS for this frame: controls = rotor speeds / w_max in [0, 1], PX4 quad-X order."""
    return channel.encode(_HIL_ACTUATOR_CONTROLS, time_usec, controls + _UNUSED, SAFETY_ARMED if armed else 0, 0)
