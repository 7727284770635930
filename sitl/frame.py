"""One control period's sensor messages, encoded by pymavlink and packed into one datagram.

Order on the wire: [HEARTBEAT, once per simulated second], ATTITUDE, NAMED_VALUE_FLOAT
SWING_A, SWING_B (with a load), [CABLE_L, CABLE_T at the cable rate, with a load],
LOCAL_POSITION_NED last: it marks the frame complete. Every time_boot_ms is simulated time.
The message objects are made once and refilled each frame.
"""
from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sitl.physics import frames

SIM_COMPONENT = 51  #: component id of the simulator
HEARTBEAT_PERIOD_US = 1_000_000


def make_mavlink(instance: int) -> mavlink.MAVLink:
    """A MAVLink 2 encoder/parser with the simulator's ids (system 1 + instance, component 51)."""
    mav = mavlink.MAVLink(None, srcSystem=1 + instance, srcComponent=SIM_COMPONENT)
    mav.robust_parsing = True
    return mav


class FrameEncoder:
    """Encodes a plant's state into the simulator's per-period datagram."""

    def __init__(self, mav: mavlink.MAVLink, has_load: bool, cable_period_us: int) -> None:
        self._mav = mav
        self._has_load = has_load
        self._cable_period_us = cable_period_us
        self._next_heartbeat_us = 0
        self._next_cable_us = 0
        self._heartbeat = mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3)
        self._attitude = mavlink.MAVLink_attitude_message(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self._swing_a = mavlink.MAVLink_named_value_float_message(0, b"SWING_A", 0.0)
        self._swing_b = mavlink.MAVLink_named_value_float_message(0, b"SWING_B", 0.0)
        self._cable_l = mavlink.MAVLink_named_value_float_message(0, b"CABLE_L", 0.0)
        self._cable_t = mavlink.MAVLink_named_value_float_message(0, b"CABLE_T", 0.0)
        self._position = mavlink.MAVLink_local_position_ned_message(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    def encode(self, t_us: int, plant) -> bytes:
        """The datagram for simulated time t_us (us) from a `sitl.physics.Plant`'s state."""
        mav = self._mav
        ms = t_us // 1000
        parts = []
        if t_us >= self._next_heartbeat_us:
            self._next_heartbeat_us = t_us - t_us % HEARTBEAT_PERIOD_US + HEARTBEAT_PERIOD_US
            parts.append(self._heartbeat.pack(mav))
        att = self._attitude
        phi, theta, psi = plant.euler
        att.roll, att.pitch, att.yaw = frames.euler_to_frd(phi, theta, psi)
        att.rollspeed, att.pitchspeed, att.yawspeed = frames.rates_flu_to_frd(plant.body_rates)
        att.time_boot_ms = ms
        parts.append(att.pack(mav))
        if self._has_load:
            alpha, beta = plant.swing
            self._swing_a.time_boot_ms = ms
            self._swing_a.value = alpha
            self._swing_b.time_boot_ms = ms
            self._swing_b.value = beta
            parts.append(self._swing_a.pack(mav))
            parts.append(self._swing_b.pack(mav))
            if t_us >= self._next_cable_us:
                self._next_cable_us = t_us - t_us % self._cable_period_us + self._cable_period_us
                self._cable_l.time_boot_ms = ms
                self._cable_l.value = plant.cable_length
                self._cable_t.time_boot_ms = ms
                self._cable_t.value = plant.tension
                parts.append(self._cable_l.pack(mav))
                parts.append(self._cable_t.pack(mav))
        pos = self._position
        pos.time_boot_ms = ms
        pos.x, pos.y, pos.z = frames.enu_to_ned(plant.pos)
        pos.vx, pos.vy, pos.vz = frames.enu_to_ned(plant.vel)
        parts.append(pos.pack(mav))
        return b"".join(parts)
