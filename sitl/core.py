"""The simulated vehicle without sockets or clocks: datagrams in, plant stepping, frames out."""

from __future__ import annotations

import logging

from pymavlink.dialects.v20 import common as mavlink

from common.link.fast_codec import FastCodec
from common.link.signing import Signer
from common.link.sim_link import SIM_LINK_MESSAGES, FrameEncoder, make_mavlink, read_actuator_packet
from sitl.actuators import MotorInput
from sitl.options import SimOptions
from sitl.scenario import build_plant

log = logging.getLogger("sitl")

_HIL_ACTUATOR_CONTROLS = mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS


class SimCore:
    """Plant, motor input and frame encoder stepped on an integer microsecond clock."""

    def __init__(self, opts: SimOptions) -> None:
        self.plant = build_plant(opts)
        params = self.plant.params
        self.period_us = opts.period_us
        self.substeps = opts.substeps
        self.t_us = 0  #: simulated time of the current state (and of the next frame), us
        self.mav = make_mavlink(opts.instance)
        if opts.key is not None:  # a keyed link: frames signed, unsigned commands dropped
            Signer(self.mav, opts.key)
        self._fast = opts.key is None  #: unsigned link: the autopilot's answer is read straight from its bytes
        self._codec = FastCodec(self.mav, SIM_LINK_MESSAGES)
        self.motors = MotorInput(params.w_max)
        self.encoder = FrameEncoder(self._codec, max(1, round(1e6 / opts.cable_rate)))
        self.answered_us: int | None = None  #: echoed time of the last actuator message, us
        self.rejected = 0  #: messages or datagrams refused (bad data, bad commands)
        self.decoded = False  #: whether the last datagram held at least one valid MAVLink message
        self._was_armed = False
        self._was_stale = True

    @property
    def t(self) -> float:
        """Simulated time, s."""
        return self.t_us * 1e-6

    def receive(self, data: bytes) -> bool:
        """Take one datagram from the autopilot; True when it held an actuator message."""
        if self._fast:
            answer = read_actuator_packet(data)
            if answer is not None:  # the usual answer, read straight from its bytes
                self.decoded = True
                time_usec, (c0, c1, c2, c3), mode = answer
                why = self.motors.command(c0, c1, c2, c3, mode, self.t)
                if why is not None:
                    self._reject(why)
                self.answered_us = time_usec
                return True
        codec = self._codec
        bad = codec.bad
        try:
            msgs = codec.parse(data)[0]
        except Exception as e:
            codec.drop_partial()
            self.decoded = False
            self._reject(f"datagram of {len(data)} bytes refused ({type(e).__name__})")
            return False
        self.decoded = bool(msgs)
        if codec.bad > bad:
            self._reject(f"{codec.bad - bad} undecodable MAVLink packet(s) in a datagram of {len(data)} bytes")
        if codec.drop_partial():
            self._reject(f"truncated datagram of {len(data)} bytes dropped")
        got = False
        for msg in msgs:
            if msg.id == _HIL_ACTUATOR_CONTROLS:
                why = self.motors.apply(msg.controls, msg.mode, self.t)
                if why is not None:
                    self._reject(why)
                self.answered_us = msg.time_usec
                got = True
        return got

    def advance(self) -> None:
        """Step the plant one control period with the rotor commands in force."""
        plant = self.plant
        speeds = self.motors.speeds(self.t)
        for _ in range(self.substeps):
            plant.step_rotors(speeds)
        self.t_us += self.period_us
        armed = self.motors.armed
        if armed != self._was_armed:
            log.info("t=%.3f s: motors %s", self.t, "armed" if armed else "disarmed")
            self._was_armed = armed
        stale = self.motors.stale(self.t)
        if stale != self._was_stale:
            if stale:
                log.warning("t=%.3f s: no rotor commands for %.1f s, motors stopped", self.t, self.motors.timeout_s)
            self._was_stale = stale

    def frame(self) -> bytes:
        """The datagram of the current state."""
        plant = self.plant
        return self.encoder.encode_state(self.t_us, plant.sensors(), plant)

    def _reject(self, why: str) -> None:
        """Count and log a refused input (the first ten, then every hundredth)."""
        self.rejected += 1
        if self.rejected <= 10 or self.rejected % 100 == 0:
            log.warning("t=%.3f s: %s (%d refused so far)", self.t, why, self.rejected)
