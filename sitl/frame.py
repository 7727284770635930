"""One control period's sensor messages, encoded by `FastCodec` and packed into one datagram.

Order on the wire: [HEARTBEAT, once per simulated second], ATTITUDE, NAMED_VALUE_FLOAT
SWING_A, SWING_B (with a load), [CABLE_L, CABLE_T at the cable rate, with a load],
LOCAL_POSITION_NED last: it marks the frame complete. Every time_boot_ms is simulated time.
"""
from __future__ import annotations

from functools import partial

from pymavlink.dialects.v20 import common as mavlink

from autopilot.link.fast_codec import FastCodec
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

    def __init__(self, codec: FastCodec, cable_period_us: int) -> None:
        """codec: the simulator's, on its MAVLink object (ids, sequence), knowing `SIM_LINK_MESSAGES`."""
        self._attitude = codec.encoder(mavlink.MAVLink_attitude_message)
        self._named = codec.encoder(mavlink.MAVLink_named_value_float_message)
        self._position = codec.encoder(mavlink.MAVLink_local_position_ned_message)
        self._heartbeat = partial(codec.encoder(mavlink.MAVLink_heartbeat_message), mavlink.MAV_TYPE_QUADROTOR,
                                  mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3)
        self._cable_period_us = cable_period_us
        self._next_heartbeat_us = 0
        self._next_cable_us = 0

    def encode(self, t_us: int, plant) -> bytes:
        """The datagram for simulated time t_us (us) from a `sitl.physics.Plant`'s state."""
        ms = t_us // 1000
        parts = []
        if t_us >= self._next_heartbeat_us:
            self._next_heartbeat_us = t_us - t_us % HEARTBEAT_PERIOD_US + HEARTBEAT_PERIOD_US
            parts.append(self._heartbeat())
        pos, vel, (phi, theta, psi), rates, swing = plant.sensors()
        parts.append(self._attitude(ms, *frames.euler_to_frd(phi, theta, psi), *frames.rates_flu_to_frd(rates)))
        if swing is not None:
            named = self._named
            alpha, beta = swing
            parts.append(named(ms, b"SWING_A", alpha))
            parts.append(named(ms, b"SWING_B", beta))
            if t_us >= self._next_cable_us:
                self._next_cable_us = t_us - t_us % self._cable_period_us + self._cable_period_us
                parts.append(named(ms, b"CABLE_L", plant.cable_length))
                parts.append(named(ms, b"CABLE_T", plant.tension))
        parts.append(self._position(ms, *frames.enu_to_ned(pos), *frames.enu_to_ned(vel)))
        return b"".join(parts)
