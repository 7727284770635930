"""The simulator link's contract, both ends: what travels each control period and how.

Simulator to autopilot, one datagram per period: [HEARTBEAT, once per simulated second],
ATTITUDE, NAMED_VALUE_FLOAT SWING_A, SWING_B (with a load), [CABLE_L, CABLE_T at the cable
rate, with a load], LOCAL_POSITION_NED last: it marks the frame complete. Every time_boot_ms
is simulated time. `FrameEncoder` writes it (simulator), `FrameAssembler` reads it into a
`Measurement` (autopilot, NED/FRD -> ENU/FLU). Autopilot to simulator: one
HIL_ACTUATOR_CONTROLS per frame (`actuator_packet`).
"""

from __future__ import annotations

import struct
import sys
from functools import partial
from typing import Any, Final

from fastcrc.crc16 import mcrf4xx  # pymavlink's own CRC dependency

from common import frames
from common.link.channel import MavChannel, mavlink
from common.link.fast_codec import HEADER_LEN, FastCodec, MessageCodec, crc_accumulate, finish_packet
from common.ports import SIM_COMPONENT
from common.sensors import Measurement

#: what the simulator link carries each period (both ends encode and decode these fast)
SIM_LINK_MESSAGES = (
    mavlink.MAVLink_attitude_message,
    mavlink.MAVLink_named_value_float_message,
    mavlink.MAVLink_local_position_ned_message,
    mavlink.MAVLink_heartbeat_message,
    mavlink.MAVLink_hil_actuator_controls_message,
)
HEARTBEAT_PERIOD_US: Final = 1_000_000
_CRC16: Final = mcrf4xx  #: a module constant (Final: compiled, no lookup by name per call)


def make_mavlink(instance: int) -> mavlink.MAVLink:
    """A MAVLink 2 encoder/parser with the simulator's ids (system 1 + instance, component 51)."""
    mav = mavlink.MAVLink(None, srcSystem=1 + instance, srcComponent=SIM_COMPONENT)
    mav.robust_parsing = True
    return mav


#: what `Plant.sensors()` gives (world ENU, FLU body rates): pos m, vel m/s, euler rad, rates rad/s, swing rad
Sensors = tuple[
    tuple[float, float, float],
    tuple[float, float, float],
    tuple[float, float, float],
    tuple[float, float, float],
    tuple[float, float] | None,
]
_MAGIC: Final = 0xFD
_LITTLE_ENDIAN: Final = sys.byteorder == "little"  #: the order of a memoryview's 16-bit items
#: one packet of a `_FrameLayout`: message id (< 256), CRC_EXTRA, payload length, the struct format of the
#: payload's variable start (wire order), the payload's constant end (not ending in a zero byte)
PacketSpec = tuple[int, int, int, str, bytes]


class _FrameLayout:
    """One composition of the simulator's frame (its packets in order, unsigned) packed by one struct into a
    buffer of its own: the variable fields as struct items, everything constant between them (the previous
    packet's CRC_EXTRA in its CRC's place, headers with their sequence numbers, constant payload ends) as one
    bytes item per run, made once per sequence number; then each CRC over a view of the buffer made once."""

    def __init__(self, packets: list[PacketSpec], sysid: int, compid: int) -> None:
        """packets: the frame's packets in order; sysid, compid: the sender's ids."""
        self.count = len(packets)
        #: per sequence number of the first packet: the constant runs, in order
        self.runs: list[tuple[bytes, ...]] = [self._runs(packets, seq, sysid, compid) for seq in range(256)]
        fmt = "<"
        at = 0
        crcs: list[tuple[int, int, int]] = []  # per packet: start, CRC position, CRC_EXTRA
        tails: list[int] = []  #: positions of payloads' last bytes that may be zero (a variable end)
        run = iter(self.runs[0])
        for _, extra, size, variable, constant in packets:
            assert struct.calcsize("<" + variable) + len(constant) == size and not constant.endswith(b"\0")
            if variable:
                fmt += f"{len(next(run))}s{variable}"
                if not constant:
                    tails.append(at + HEADER_LEN + size - 1)
            crcs.append((at, at + HEADER_LEN + size, extra))
            at += HEADER_LEN + size + 2
        fmt += f"{len(next(run))}s"
        self.struct = struct.Struct(fmt)
        assert self.struct.size == at
        self.pack_into = self.struct.pack_into
        self.buf = bytearray(at)
        view = memoryview(self.buf)
        # the buffer as 16-bit words (native order) from an even and from an odd offset: each CRC one item
        words = (view[: at - at % 2].cast("H"), view[1 : at - (at - 1) % 2].cast("H"))
        #: per packet, the bytes its CRC covers (after the magic, up to the CRC_EXTRA byte), and the CRC's place:
        #: the words view and index
        self.crcs: tuple[tuple[memoryview, Any, Any], ...] = tuple(  # Any: items set as they come
            (view[a + 1 : c + 1], words[c % 2], c // 2) for a, c, _ in crcs
        )
        #: per packet, its header after the magic and its payload (for `finish_packet`), and its CRC_EXTRA
        self.bodies: tuple[tuple[memoryview, bytes], ...] = tuple((view[a + 1 : c], bytes((e,))) for a, c, e in crcs)
        self.tails: tuple[Any, ...] = tuple(tails)  # Any: an index as it is (no boxing per use)
        self.tobytes = view.tobytes  #: the buffer's bytes, copied

    @staticmethod
    def _runs(packets: list[PacketSpec], seq: int, sysid: int, compid: int) -> tuple[bytes, ...]:
        """The constant runs between the variable fields when the first packet has sequence number seq."""
        runs = []
        pending = b""
        for k, (kind, extra, size, variable, constant) in enumerate(packets):
            pending += bytes((_MAGIC, size, 0, 0, (seq + k) & 0xFF, sysid, compid, kind, 0, 0))
            if variable:
                runs.append(pending)
                pending = b""
            pending += constant + bytes((extra, 0))  # the CRC's place holds CRC_EXTRA until the CRC is known
        runs.append(pending)
        return tuple(runs)


class FrameEncoder:
    """Encodes a plant's state into the simulator's per-period datagram."""

    def __init__(self, codec: FastCodec, cable_period_us: int) -> None:
        """codec: the simulator's, on its MAVLink object (ids, sequence), knowing `SIM_LINK_MESSAGES`; the
        ids are the object's at this call."""
        mav = self._mav = codec.mav
        self._attitude = codec.encoder(mavlink.MAVLink_attitude_message)
        self._named = codec.encoder(mavlink.MAVLink_named_value_float_message)
        self._position = codec.encoder(mavlink.MAVLink_local_position_ned_message)
        heartbeat = (mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3)
        self._heartbeat = partial(codec.encoder(mavlink.MAVLink_heartbeat_message), *heartbeat)
        # unsigned frames: one struct per composition of the frame (`_FrameLayout`), the payloads in wire order
        attitude = codec.message_codec(mavlink.MAVLink_attitude_message)
        named = codec.message_codec(mavlink.MAVLink_named_value_float_message)
        position = codec.message_codec(mavlink.MAVLink_local_position_ned_message)
        beat = codec.message_codec(mavlink.MAVLink_heartbeat_message)
        assert attitude is not None and named is not None and position is not None and beat is not None
        # the wire orders (MAVLink's: by field size) the items below are written in
        assert attitude.order == (0, 1, 2, 3, 4, 5, 6) and position.order == (0, 1, 2, 3, 4, 5, 6)
        assert named.order == (0, 2, 1)  # time_boot_ms, value, name
        assert attitude.id_hi == position.id_hi == named.id_hi == beat.id_hi == 0

        def spec(codec: MessageCodec, variable: str, constant: bytes = b"") -> PacketSpec:
            return codec.id_lo, codec.extra[0], struct.calcsize("<" + variable) + len(constant), variable, constant

        # the heartbeat's payload is a constant; the names sent have 7 characters: the payload ends at the name's
        # last character (never truncated)
        self._beat_spec = spec(beat, "", beat.pack(*(heartbeat[j] for j in beat.order)))
        self._attitude_spec = spec(attitude, "I6f")
        self._swing_specs = [spec(named, "If", b"SWING_A"), spec(named, "If", b"SWING_B")]
        self._cable_specs = [spec(named, "If", b"CABLE_L"), spec(named, "If", b"CABLE_T")]
        self._position_spec = spec(position, "I6f")
        self._ids = (mav.srcSystem, mav.srcComponent)
        self._signing = mav.signing  #: the MAVLink object's signing state (pymavlink keeps the one object)
        #: by composition (1: heartbeat, 2: a load's swing, 4: the cable's truth), each made at its first frame
        self._layouts: list[_FrameLayout | None] = [None] * 8
        self._cable_period_us = cable_period_us
        self._next_heartbeat_us = 0
        self._next_cable_us = 0

    def _layout(self, composition: int) -> _FrameLayout:
        """The layout of one composition (1: heartbeat, 2: swing, 4: cable), made once."""
        layout = self._layouts[composition]
        if layout is None:
            packets = ([self._beat_spec] if composition & 1 else []) + [self._attitude_spec]
            packets += (self._swing_specs if composition & 2 else []) + (self._cable_specs if composition & 4 else [])
            layout = _FrameLayout(packets + [self._position_spec], *self._ids)
            self._layouts[composition] = layout
        return layout

    def encode(self, t_us: int, plant: Any) -> bytes:
        """The datagram for simulated time t_us (us) from a `sitl.physics.Plant`'s state (or anything with its
        `sensors()`, `cable_length` and `tension`)."""
        return self.encode_state(t_us, plant.sensors(), plant)

    def encode_state(self, t_us: int, sensors: Sensors, plant: Any) -> bytes:
        """The datagram for simulated time t_us (us) of a plant's `sensors()` (world ENU, FLU body rates); its
        `cable_length` (m) and `tension` (N) are read on the frames that carry them."""
        ms = t_us // 1000
        heartbeat = t_us >= self._next_heartbeat_us
        if heartbeat:
            self._next_heartbeat_us = t_us - t_us % HEARTBEAT_PERIOD_US + HEARTBEAT_PERIOD_US
        cable = t_us >= self._next_cable_us
        if cable:
            self._next_cable_us = t_us - t_us % self._cable_period_us + self._cable_period_us
        pos, vel, (phi, theta, psi), rates, swing = sensors
        roll, pitch, yaw = frames.euler_to_frd(phi, theta, psi)
        p, q, r = frames.rates_flu_to_frd(rates)
        north, east, down = frames.enu_to_ned(pos)
        vn, ve, vd = frames.enu_to_ned(vel)
        mav = self._mav
        if self._signing.sign_outgoing:  # a keyed link: each packet signed by the codec
            parts = []
            if heartbeat:
                parts.append(self._heartbeat())
            parts.append(self._attitude(ms, roll, pitch, yaw, p, q, r))
            if swing is not None:
                named = self._named
                parts.append(named(ms, b"SWING_A", swing[0]))
                parts.append(named(ms, b"SWING_B", swing[1]))
                if cable:
                    parts.append(named(ms, b"CABLE_L", plant.cable_length))
                    parts.append(named(ms, b"CABLE_T", plant.tension))
            parts.append(self._position(ms, north, east, down, vn, ve, vd))
            return b"".join(parts)
        seq: int = mav.seq
        t: object = ms  # boxed once, passed four to six times
        if swing is None:
            layout = self._layout(1 if heartbeat else 0)
            buf = layout.buf
            run = layout.runs[seq]
            layout.pack_into(
                buf, 0, run[0], t, roll, pitch, yaw, p, q, r, run[1], t, north, east, down, vn, ve, vd, run[2]
            )
        elif not cable:
            layout = self._layout(3 if heartbeat else 2)
            buf = layout.buf
            run = layout.runs[seq]
            a, b = swing
            layout.pack_into(
                buf, 0, run[0], t, roll, pitch, yaw, p, q, r, run[1], t, a, run[2], t, b, run[3],
                t, north, east, down, vn, ve, vd, run[4],
            )  # fmt: skip
        else:
            layout = self._layout(7 if heartbeat else 6)
            buf = layout.buf
            run = layout.runs[seq]
            a, b = swing
            length, tension = plant.cable_length, plant.tension
            layout.pack_into(
                buf, 0, run[0], t, roll, pitch, yaw, p, q, r, run[1], t, a, run[2], t, b, run[3],
                t, length, run[4], t, tension, run[5], t, north, east, down, vn, ve, vd, run[6],
            )  # fmt: skip
        mav.seq = (seq + layout.count) & 0xFF
        for at in layout.tails:
            if buf[at] == 0:  # a zero tail, which MAVLink 2 drops (a yaw rate or a down velocity of +0)
                return b"".join([finish_packet(bytes(body), extra) for body, extra in layout.bodies])
        if _LITTLE_ENDIAN:
            for view, words, at in layout.crcs:
                crc: Any = _CRC16(view)  # as it comes (no unboxing and boxing again)
                words[at] = crc
        else:
            for view, words, at in layout.crcs:
                swapped: int = _CRC16(view)
                words[at] = (swapped & 0xFF) << 8 | swapped >> 8
        return layout.tobytes()


SAFETY_ARMED: Final[int] = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_ATTITUDE = mavlink.MAVLINK_MSG_ID_ATTITUDE
_NAMED_VALUE_FLOAT = mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT
_LOCAL_POSITION_NED = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED


#: the frame's payloads as `FrameAssembler.frame` reads them, in MAVLink's wire order (zero-padded back to full
#: length when MAVLink 2 truncated their zero tail); module constants are Final: compiled, no lookup per use
_SIX_FLOATS: Final = struct.Struct("<I6f")  # ATTITUDE and LOCAL_POSITION_NED: time_boot_ms and six floats
_NAMED: Final = struct.Struct("<If10s")  # NAMED_VALUE_FLOAT: time_boot_ms, value, name
assert mavlink.MAVLink_attitude_message.unpacker.format == "<Iffffff"
assert mavlink.MAVLink_local_position_ned_message.unpacker.format == "<Iffffff"
assert mavlink.MAVLink_named_value_float_message.unpacker.format == _NAMED.format
assert _SIX_FLOATS.size == 28 and _NAMED.size == 18
_ATTITUDE_ID: Final = 30
_NAMED_ID: Final = 251
_POSITION_ID: Final = 32
_HEARTBEAT_ID: Final = 0
assert (_ATTITUDE_ID, _NAMED_ID, _POSITION_ID, _HEARTBEAT_ID) == (
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    mavlink.MAVLINK_MSG_ID_HEARTBEAT,
)
_ATTITUDE_EXTRA: Final = 39
_NAMED_EXTRA: Final = 170
_POSITION_EXTRA: Final = 185
_HEARTBEAT_EXTRA: Final = 50
assert (_ATTITUDE_EXTRA, _NAMED_EXTRA, _POSITION_EXTRA, _HEARTBEAT_EXTRA) == (
    mavlink.MAVLink_attitude_message.crc_extra,
    mavlink.MAVLink_named_value_float_message.crc_extra,
    mavlink.MAVLink_local_position_ned_message.crc_extra,
    mavlink.MAVLink_heartbeat_message.crc_extra,
)
_HEARTBEAT_LEN: Final = 9
assert mavlink.MAVLink_heartbeat_message.unpacker.size == _HEARTBEAT_LEN
_SWING_A: Final = b"SWING_A\0\0\0"
_SWING_B: Final = b"SWING_B\0\0\0"
_SWING_A7: Final = b"SWING_A"
_SWING_B7: Final = b"SWING_B"
#: NAMED_VALUE_FLOAT with a 7-character name (the zero tail of its 10 dropped): time_boot_ms, value, name
_NAMED7: Final = struct.Struct("<If7s")
_NAMED7_LEN: Final = 15
assert _NAMED7.size == _NAMED7_LEN
#: the bound functions the frame path calls (module constants: no attribute lookup per call)
_unpack_six: Final = _SIX_FLOATS.unpack
_unpack_six_from: Final = _SIX_FLOATS.unpack_from
_unpack_named: Final = _NAMED.unpack
_unpack_named7: Final = _NAMED7.unpack_from


#: the usual frame, read in one call: ATTITUDE, NAMED_VALUE_FLOAT SWING_A and SWING_B (7-character names), then
#: LOCAL_POSITION_NED, none truncated (no heartbeat or cable packets this period): each packet's payload and CRC
#: (the headers are checked byte by byte, the CRCs computed over the packets' bytes)
_USUAL: Final = struct.Struct("<10xI6fH10xIf7sH10xIf7sH10xI6fH")
_unpack_usual: Final = _USUAL.unpack
_USUAL_LEN: Final = 134
assert _USUAL.size == _USUAL_LEN
#: where each of its packets starts, and its payload length
_U1: Final = 40
_U2: Final = 67
_U3: Final = 94


class FrameAssembler:
    """Collects a frame's messages; LOCAL_POSITION_NED completes it into a Measurement.

    `frame` reads a whole datagram of the simulator's layout straight from its bytes (each packet's
    CRC checked, no message objects); `measurements` takes parsed messages of any datagram."""

    def __init__(self) -> None:
        self._euler = (0.0, 0.0, 0.0)
        self._rates = (0.0, 0.0, 0.0)
        self._swing_a: float | None = None
        self._swing_b: float | None = None
        self.packets: list[bytes] = []  #: the packets of the last datagram `frame` read (when asked to keep them)

    def frame(self, data: bytes, keep: bool) -> Measurement | None:
        """The Measurement of one datagram that is exactly one simulator frame: unsigned MAVLink 2 packets of
        HEARTBEAT, ATTITUDE, NAMED_VALUE_FLOAT and LOCAL_POSITION_NED (last), each with a good CRC; None for
        any other datagram (unknown or signed packets, a bad CRC, bytes left over, no LOCAL_POSITION_NED at
        the end), which then goes to the generic parser, whose verdict counts. keep: the packets' bytes are
        kept in `packets` (for the tlog)."""
        n = len(data)
        if n == _USUAL_LEN:
            usual = self._usual(data, keep)
            if usual is not None:
                return usual
        i = 0
        euler, rates = self._euler, self._rates
        swing_a = swing_b = 0.0
        has_a = has_b = False
        packets = self.packets
        if keep:
            packets.clear()
        while i + 12 <= n:  # the header read byte by byte: magic, len, incompat flags, ..., msgid (24 bit)
            plen = data[i + 1]
            end = i + 12 + plen
            if data[i] != 0xFD or data[i + 2] != 0 or data[i + 8] != 0 or data[i + 9] != 0 or end > n:
                return None
            kind = data[i + 7]
            if kind == _ATTITUDE_ID:
                extra, size = _ATTITUDE_EXTRA, 28
            elif kind == _NAMED_ID:
                extra, size = _NAMED_EXTRA, 18
            elif kind == _POSITION_ID:
                extra, size = _POSITION_EXTRA, 28
            elif kind == _HEARTBEAT_ID:
                extra, size = _HEARTBEAT_EXTRA, _HEARTBEAT_LEN
            else:
                return None
            if (
                plen > size
                or crc_accumulate(_CRC16(data[i + 1 : end - 2]), extra) != data[end - 2] | data[end - 1] << 8
            ):
                return None
            if keep:
                packets.append(data[i:end])
            start = i + 10
            i = end
            if kind == _HEARTBEAT_ID:
                continue
            if kind == _NAMED_ID:
                if plen == _NAMED7_LEN:  # the simulator's names (7 characters): read in place
                    named = _unpack_named7(data, start)
                else:
                    payload = data[start : end - 2]
                    named = _unpack_named(payload + bytes(size - plen) if plen < size else payload)
                name: bytes = named[2]
                if name == _SWING_A or name == _SWING_A7:
                    swing_a, has_a = named[1], True
                elif name == _SWING_B or name == _SWING_B7:
                    swing_b, has_b = named[1], True  # CABLE_L / CABLE_T are ground truth: not for the autopilot
                continue
            if plen == size:
                six = _unpack_six_from(data, start)
            else:  # MAVLink 2 truncated the zero tail: padded back
                six = _unpack_six(data[start : end - 2] + bytes(size - plen))
            ms: int
            f1: float
            f2: float
            f3: float
            f4: float
            f5: float
            f6: float
            ms, f1, f2, f3, f4, f5, f6 = six
            if kind == _ATTITUDE_ID:
                euler = frames.frd_to_euler(f1, f2, f3)
                rates = (f4, -f5, -f6)
                continue
            if i != n:  # LOCAL_POSITION_NED ends the frame
                return None
            self._euler, self._rates = euler, rates
            self._swing_a = self._swing_b = None
            return Measurement(
                ms * 1e-3, (f2, f1, -f3), (f5, f4, -f6), euler, rates, (swing_a, swing_b) if has_a and has_b else None
            )
        return None

    def _usual(self, data: bytes, keep: bool) -> Measurement | None:
        """`frame` of a datagram of the usual frame's length (`_USUAL`): its Measurement when it has that layout
        and every CRC is good, else None (the packet-by-packet reading then decides). The bytes checked are the
        ones that reading checks: magic, length, incompat flags and message id of each packet."""
        if not (
            data[0] == 0xFD
            and data[1] == 28
            and data[2] == 0
            and data[7] == _ATTITUDE_ID
            and data[8] == 0
            and data[9] == 0
            and data[_U1] == 0xFD
            and data[_U1 + 1] == _NAMED7_LEN
            and data[_U1 + 2] == 0
            and data[_U1 + 7] == _NAMED_ID
            and data[_U1 + 8] == 0
            and data[_U1 + 9] == 0
            and data[_U2] == 0xFD
            and data[_U2 + 1] == _NAMED7_LEN
            and data[_U2 + 2] == 0
            and data[_U2 + 7] == _NAMED_ID
            and data[_U2 + 8] == 0
            and data[_U2 + 9] == 0
            and data[_U3] == 0xFD
            and data[_U3 + 1] == 28
            and data[_U3 + 2] == 0
            and data[_U3 + 7] == _POSITION_ID
            and data[_U3 + 8] == 0
            and data[_U3 + 9] == 0
        ):
            return None
        ms: int
        roll: float
        pitch: float
        yaw: float
        p: float
        q: float
        r: float
        a: float
        b: float
        f1: float
        f2: float
        f3: float
        f4: float
        f5: float
        f6: float
        name_a: bytes
        name_b: bytes
        crc0: int
        crc1: int
        crc2: int
        crc3: int
        _, roll, pitch, yaw, p, q, r, crc0, _, a, name_a, crc1, _, b, name_b, crc2, ms, f1, f2, f3, f4, f5, f6, crc3 = (
            _unpack_usual(data)
        )
        if (
            name_a != _SWING_A7
            or name_b != _SWING_B7
            or crc_accumulate(_CRC16(data[1 : _U1 - 2]), _ATTITUDE_EXTRA) != crc0
            or crc_accumulate(_CRC16(data[_U1 + 1 : _U2 - 2]), _NAMED_EXTRA) != crc1
            or crc_accumulate(_CRC16(data[_U2 + 1 : _U3 - 2]), _NAMED_EXTRA) != crc2
            or crc_accumulate(_CRC16(data[_U3 + 1 : _USUAL_LEN - 2]), _POSITION_EXTRA) != crc3
        ):
            return None
        if keep:
            packets = self.packets
            packets.clear()
            packets.append(data[:_U1])
            packets.append(data[_U1:_U2])
            packets.append(data[_U2:_U3])
            packets.append(data[_U3:])
        euler = frames.frd_to_euler(roll, pitch, yaw)
        rates = (p, -q, -r)
        self._euler, self._rates = euler, rates
        self._swing_a = self._swing_b = None
        return Measurement(ms * 1e-3, (f2, f1, -f3), (f5, f4, -f6), euler, rates, (a, b))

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
                out.append(  # positional: the cheaper call of an interpreted class (t, pos, vel, euler, rates, swing)
                    Measurement(
                        msg.time_boot_ms * 1e-3,
                        frames.ned_to_enu((msg.x, msg.y, msg.z)),
                        frames.ned_to_enu((msg.vx, msg.vy, msg.vz)),
                        self._euler,
                        self._rates,
                        (a, b) if a is not None and b is not None else None,
                    )
                )
        return out


_HIL_ACTUATOR_CONTROLS: Final = mavlink.MAVLink_hil_actuator_controls_message
_UNUSED = (0.0,) * 12  # not Final: mypyc does not set a Final tuple made by an operation
#: HIL_ACTUATOR_CONTROLS in MAVLink's wire order (time_usec, flags, controls[16], mode): the header and the
#: fields up to the four rotors packed each frame, the twelve unused controls and the mode a constant tail
assert _HIL_ACTUATOR_CONTROLS.unpacker.format == "<QQ16fB"
_ACTUATOR_HEAD: Final = struct.Struct("<BBBBBBHBQQ4f")
_pack_actuator_head: Final = _ACTUATOR_HEAD.pack  #: bound once (a module constant: no lookup per frame)
_ACTUATOR_LEN: Final = 81
assert struct.calcsize("<QQ16fB") == _ACTUATOR_LEN
_ACTUATOR_ID: Final[int] = _HIL_ACTUATOR_CONTROLS.id
_ACTUATOR_EXTRA: Final = bytes((_HIL_ACTUATOR_CONTROLS.crc_extra,))
_ACTUATOR_TAIL_ARMED: Final = bytes(12 * 4) + bytes((SAFETY_ARMED,))
_ACTUATOR_TAIL_DISARMED: Final = bytes(12 * 4 + 1)


_ACTUATOR_EXTRA_BYTE: Final[int] = _HIL_ACTUATOR_CONTROLS.crc_extra
#: what the simulator reads of HIL_ACTUATOR_CONTROLS: time_usec, flags, the four rotors (the rest unused), mode
_ACTUATOR_READ: Final = struct.Struct("<QQ4f48xB")
assert _ACTUATOR_READ.size == _ACTUATOR_LEN
#: module constants (Final: compiled, no lookup by name per call), the struct's functions bound once
_READ_FROM: Final = _ACTUATOR_READ.unpack_from
_READ: Final = _ACTUATOR_READ.unpack


def read_actuator_packet(data: bytes) -> tuple[int, tuple[float, float, float, float], int] | None:
    """(time_usec, controls[0..3], mode) of a datagram that is exactly one unsigned MAVLink 2
    HIL_ACTUATOR_CONTROLS with a good CRC (the autopilot's answer); None for any other datagram, which then
    goes to the generic parser."""
    n = len(data)
    if n < 12 or data[0] != 0xFD or data[2] != 0:
        return None
    plen = data[1]
    if n != plen + 12 or plen > _ACTUATOR_LEN or data[7] | data[8] << 8 | data[9] << 16 != _ACTUATOR_ID:
        return None
    if crc_accumulate(_CRC16(data[1 : n - 2]), _ACTUATOR_EXTRA_BYTE) != data[n - 2] | data[n - 1] << 8:
        return None
    if plen == _ACTUATOR_LEN:  # armed: the mode byte ends it, nothing truncated
        time_usec, _, c0, c1, c2, c3, mode = _READ_FROM(data, 10)
    else:
        time_usec, _, c0, c1, c2, c3, mode = _READ(data[10 : n - 2] + bytes(_ACTUATOR_LEN - plen))
    return time_usec, (c0, c1, c2, c3), mode


def actuator_packet(
    channel: MavChannel, time_usec: int, controls: tuple[float, float, float, float], armed: bool
) -> bytes:
    """HIL_ACTUATOR_CONTROLS for this frame: controls = rotor speeds / w_max in [0, 1], PX4 quad-X order
    (written to the channel's tlog)."""
    mav = channel.mav
    if mav.signing.sign_outgoing or not channel.codec.has(_ACTUATOR_ID):
        return channel.encode(_HIL_ACTUATOR_CONTROLS, time_usec, controls + _UNUSED, SAFETY_ARMED if armed else 0, 0)
    seq = mav.seq
    mav.seq = (seq + 1) & 0xFF
    c0, c1, c2, c3 = controls
    head = _pack_actuator_head(
        _ACTUATOR_LEN, 0, 0, seq, channel.sysid, channel.compid, _ACTUATOR_ID, 0, time_usec, 0, c0, c1, c2, c3
    )
    buf = finish_packet(head + (_ACTUATOR_TAIL_ARMED if armed else _ACTUATOR_TAIL_DISARMED), _ACTUATOR_EXTRA)
    tlog = channel.tlog
    if tlog is not None:
        tlog.write(channel.time_us, (buf,))
    return buf
