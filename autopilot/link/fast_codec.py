"""MAVLink 2 packets of a few frequent messages, encoded and decoded with one struct call each.

pymavlink parses byte by byte and builds an object per message (about 7 us a message here),
and the simulator link carries four to six messages each way every millisecond. `FastCodec`
encodes and decodes the message types it is given straight from pymavlink's own definitions
of them (wire field order, struct format, CRC_EXTRA) and hands every other packet (other
ids, signed, MAVLink 1, damaged) to the pymavlink parser of the same MAVLink object. The
bytes on the wire are the ones pymavlink makes (tested); decoded messages are light tuples
with pymavlink's field names, `get_type()` and `id`.
"""
from __future__ import annotations

import struct
from collections import namedtuple
from typing import Any, Iterable

from fastcrc.crc16 import mcrf4xx  # pymavlink's own CRC dependency
from pymavlink.dialects.v20 import common as mavlink

_HEADER = struct.Struct("<BBBBBBHB")  # after the magic: len, incompat, compat, seq, sysid, compid, msgid (24 bit)
_CRC = struct.Struct("<H")
MAGIC_V2 = 0xFD
HEADER_LEN = 10
MIN_PACKET = HEADER_LEN + 1 + 2  #: header, one payload byte, checksum


class _Spec:
    """What one message type needs on the fast path."""

    __slots__ = ("msg_id", "id_lo", "id_hi", "extra", "struct", "size", "light", "order", "groups", "arrays",
                 "chars")

    def __init__(self, cls: type) -> None:
        self.msg_id = cls.id
        self.id_lo, self.id_hi = cls.id & 0xFFFF, cls.id >> 16
        self.extra = bytes([cls.crc_extra])
        self.struct = struct.Struct(cls.unpacker.format)
        self.size = self.struct.size
        order = [cls.fieldnames.index(name) for name in cls.ordered_fieldnames]
        kinds = [cls.fieldtypes[j] for j in order]
        # per wire field: ("s", 1) a scalar, ("a", n) an array of n, ("c", n) a char[n] string
        self.groups = [("c", n) if kind == "char" else ("a", n) if n else ("s", 1)
                       for kind, n in zip(kinds, cls.array_lengths)]  # array_lengths is in wire order
        self.arrays = any(kind == "a" for kind, _ in self.groups)
        self.chars = [k for k, (kind, _) in enumerate(self.groups) if kind == "c"]
        self.order = None if order == list(range(len(order))) else order  #: wire position -> constructor position
        self.light = _light_type(cls)


def _light_type(cls: type) -> type:
    """A tuple type holding a decoded message: pymavlink's field names, get_type() and id."""
    base = namedtuple(cls.msgname, cls.ordered_fieldnames)
    name = cls.msgname
    return type(name, (base,), {"__slots__": (), "id": cls.id, "msgname": name,
                                 "get_type": lambda self: name})


class FastCodec:
    """Encodes and parses the given message types of one pymavlink MAVLink object (its ids and sequence)."""

    def __init__(self, mav: mavlink.MAVLink, classes: Iterable[type]) -> None:
        self.mav = mav
        self.bad = 0  #: packets that could not be decoded (bad checksum, unknown id, garbage)
        self._by_id: dict[int, _Spec] = {}
        self._by_cls: dict[type, _Spec] = {}
        for cls in classes:
            spec = _Spec(cls)
            self._by_id[spec.msg_id] = spec
            self._by_cls[cls] = spec

    def encode(self, cls: type, *values: Any) -> bytes:
        """One packet of message type cls from its fields in pymavlink's constructor order, char fields as
        bytes (advances seq); types not given to the codec, and every type on a signing link, are packed
        by pymavlink."""
        mav = self.mav
        spec = self._by_cls.get(cls)
        if spec is None or mav.signing.sign_outgoing:  # pymavlink owns the signing keys and timestamps
            buf = cls(*values).pack(mav)
        else:
            order = spec.order
            if order is not None:
                values = [values[j] for j in order]
            if spec.arrays:
                values = _flattened(spec, values)
            payload = spec.struct.pack(*values).rstrip(b"\0") or b"\0"  # MAVLink 2 drops trailing zeros
            body = _HEADER.pack(len(payload), 0, 0, mav.seq, mav.srcSystem, mav.srcComponent,
                                spec.id_lo, spec.id_hi) + payload
            buf = b"\xfd" + body + _CRC.pack(mcrf4xx(spec.extra, mcrf4xx(body, 0xFFFF)))
        mav.seq = (mav.seq + 1) & 0xFF
        return buf

    def parse(self, data: bytes) -> tuple[list, list[bytes]]:
        """Decodable messages in one datagram and the raw bytes of each; other packets go through pymavlink."""
        msgs: list = []
        raws: list[bytes] = []
        by_id, unpack_header = self._by_id, _HEADER.unpack_from
        i, n = 0, len(data)
        while i < n:
            if n - i < MIN_PACKET or data[i] != MAGIC_V2:
                self._slow(data[i:], msgs, raws)
                break
            plen, flags, _, _, _, _, id_lo, id_hi = unpack_header(data, i + 1)
            end = i + HEADER_LEN + plen + 2
            spec = by_id.get(id_lo | id_hi << 16)
            if spec is None or flags or end > n:
                end = min(end + (13 if flags & mavlink.MAVLINK_IFLAG_SIGNED else 0), n)
                self._slow(data[i:end], msgs, raws)
                i = end
                continue
            packet = data[i:end]
            i = end
            if mcrf4xx(spec.extra, mcrf4xx(packet[1:-2], 0xFFFF)) != packet[-2] | packet[-1] << 8:
                self._slow(packet, msgs, raws)  # pymavlink reports the bad checksum its way
                continue
            if plen < spec.size:
                flat = spec.struct.unpack(packet[HEADER_LEN:-2] + bytes(spec.size - plen))
            else:
                flat = spec.struct.unpack_from(packet, HEADER_LEN)
            if spec.arrays:
                flat = _grouped(spec, flat)
            elif spec.chars:
                flat = list(flat)
                for k in spec.chars:
                    flat[k] = _text(flat[k])
            msgs.append(spec.light._make(flat))
            raws.append(packet)
        return msgs, raws

    def _slow(self, chunk: bytes, msgs: list, raws: list[bytes]) -> None:
        """Parse chunk with pymavlink, counting what it cannot decode in `bad` (raises MAVError on bad
        data when the MAVLink object is not robust)."""
        for m in self.mav.parse_buffer(chunk) or ():
            kind = m.get_type()
            if kind == "BAD_DATA" or kind.startswith("UNKNOWN_"):
                self.bad += 1
            else:
                msgs.append(m)
                raws.append(bytes(m.get_msgbuf()))


def _text(raw: bytes) -> str:
    """A char[n] field as pymavlink gives it: up to the first NUL."""
    return raw.split(b"\0", 1)[0].decode("ascii", "replace")


def _flattened(spec: _Spec, values: list) -> list:
    """Wire-order field values with arrays spread out, for struct.pack."""
    flat: list = []
    for (kind, n), v in zip(spec.groups, values):
        if kind == "a":
            flat.extend(v[:n])
        else:
            flat.append(v)
    return flat


def _grouped(spec: _Spec, flat: tuple) -> list:
    """Wire-order field values with arrays as lists and char strings as str, as pymavlink gives them."""
    out, k = [], 0
    for kind, n in spec.groups:
        if kind == "a":
            out.append(list(flat[k:k + n]))
            k += n
        elif kind == "c":
            out.append(_text(flat[k]))
            k += 1
        else:
            out.append(flat[k])
            k += 1
    return out


#: what the simulator link carries each period (both ends encode and decode these fast)
SIM_LINK_MESSAGES = (mavlink.MAVLink_attitude_message, mavlink.MAVLink_named_value_float_message,
                     mavlink.MAVLink_local_position_ned_message, mavlink.MAVLink_heartbeat_message,
                     mavlink.MAVLink_hil_actuator_controls_message)
