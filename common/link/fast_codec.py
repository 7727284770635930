"""MAVLink 2 packets of a few frequent messages, encoded and decoded with one struct call each.

pymavlink parses byte by byte and builds an object per message (about 7 us a message here),
and the simulator link carries four to six messages each way every millisecond. `FastCodec`
encodes and decodes the message types it is given straight from pymavlink's own definitions
of them (wire field order, struct format, CRC_EXTRA), one `MessageCodec` per type set up at
start (compiled with the rest, README), and hands every other packet (other ids, MAVLink 1,
damaged, signed ones on an unkeyed object) to the pymavlink parser of the same MAVLink object.
The bytes on the wire are the ones pymavlink makes (tested); decoded messages are light tuples
with pymavlink's field names, `get_type()` and `id`.

Signing (`common.link.signing`): when the MAVLink object's `signing` has a key, the codec signs
what it encodes with it and accepts its types only correctly signed with a new timestamp (its
`check_signature`, the `Signer`'s) or allowed unsigned; the unkeyed path is the one it was, one
attribute test more per datagram and per encoded packet.
"""

from __future__ import annotations

import struct
from collections import namedtuple
from collections.abc import Callable, Iterable
from functools import partial
from typing import Any, Final

from fastcrc.crc16 import mcrf4xx  # pymavlink's own CRC dependency
from pymavlink.dialects.v20 import common as mavlink

from common.link.signing import sign_packet

_HEADER = struct.Struct("<BBBBBBHB")  # after the magic: len, incompat, compat, seq, sysid, compid, msgid (24 bit)
_PEEK = struct.Struct("<BBB4xHB")  # what parsing needs of a header: magic, len, incompat flags, msgid
_CRC: Final = struct.Struct("<H")
MAGIC_V2 = 0xFD
HEADER_LEN = 10
BODY_HEADER_LEN: Final = 9  #: the header without the magic
SIGNATURE_LEN = 13
IFLAG_SIGNED = mavlink.MAVLINK_IFLAG_SIGNED

Encoder = Callable[..., bytes]


MessageClass = Any  #: a pymavlink message class (MAVLink_attitude_message, ...)
_named_tuple: Any = namedtuple  # called with names known only at run time (mypy checks only literal ones)


def _light_type(cls: MessageClass) -> type:
    """A tuple type holding a decoded message: pymavlink's field names (wire order), get_type() and id."""
    base = _named_tuple(cls.msgname, cls.ordered_fieldnames)
    name = cls.msgname
    return type(name, (base,), {"__slots__": (), "id": cls.id, "msgname": name, "get_type": lambda self: name})


_tuple_new: Any = tuple.__new__  # makes a light tuple from the decoded fields without a copy


def _message_codec_or_none(cls: type) -> MessageCodec | None:
    """A codec of a class of pymavlink's generated dialect (its pack() reads the attributes `MessageCodec`
    knows), or None for any other (a class of our own with a pack() of its own)."""
    if getattr(cls, "__module__", None) != mavlink.__name__:
        return None
    try:
        return MessageCodec(cls)
    except (AttributeError, ValueError, TypeError, struct.error):
        return None


def pymavlink_packet(mav: mavlink.MAVLink, msg: mavlink.MAVLink_message) -> bytes:
    """One packet of a pymavlink message object, packed by pymavlink (advances seq, signs if set)."""
    buf = msg.pack(mav)
    mav.seq = (mav.seq + 1) & 0xFF
    return buf


class MessageCodec:
    """Encoder and decoder of one message type, set up once from pymavlink's definition of it."""

    def __init__(self, cls: MessageClass) -> None:
        self.cls = cls
        self.id_lo, self.id_hi = cls.id & 0xFFFF, cls.id >> 16
        self.extra = bytes([cls.crc_extra])
        packer = struct.Struct(cls.unpacker.format)
        self.size, self.pack, self.unpack, self.unpack_from = (
            packer.size,
            packer.pack,
            packer.unpack,
            packer.unpack_from,
        )
        #: per wire field (array_lengths is in wire order): constructor index, array length (0: one item), char
        wire = []
        for name, n in zip(cls.ordered_fieldnames, cls.array_lengths):
            j = cls.fieldnames.index(name)
            char = cls.fieldtypes[j] == "char"  # one struct item: bytes in, str out (up to the first NUL)
            wire.append((j, 0 if char else n, char))
        self.wire: tuple[tuple[int, int, bool], ...] = tuple(wire)
        self.plain = all(n == 0 and not char for _, n, char in wire)  #: the struct's items are the fields
        #: no arrays: the struct's items are the fields but for the char ones, at these indices (text there)
        self.texts_at: tuple[int, ...] | None = (
            tuple(k for k, (_, _, char) in enumerate(wire) if char) if all(n == 0 for _, n, _ in wire) else None
        )
        #: constructor index of each wire field, in wire order
        self.order: tuple[int, ...] = tuple(j for j, _, _ in wire)
        #: per wire field, the attribute of a pymavlink message object its pack() reads (a char field's raw bytes)
        #: and the array length (0: one item)
        self.attributes: tuple[tuple[str, int], ...] = tuple(
            ("_" + name + "_raw" if char else name, n) for name, (_, n, char) in zip(cls.ordered_fieldnames, wire)
        )
        self.light = _light_type(cls)
        #: the header after the magic and the whole payload, packed in one call
        self.body = struct.Struct(_HEADER.format + cls.unpacker.format.lstrip("<=!"))

    def items_of(self, msg: mavlink.MAVLink_message) -> tuple:
        """The struct's items (wire order, arrays spread out) of a pymavlink message object of this type."""
        items: list[Any] = []
        for attribute, n in self.attributes:
            value = getattr(msg, attribute)
            if n:
                items.extend(value[:n])
            else:
                items.append(value)
        return tuple(items)

    def encode(self, mav: mavlink.MAVLink, *values: Any) -> bytes:
        """One packet from the fields in pymavlink's constructor order, char fields as bytes (advances seq)."""
        items: list[Any] = []
        for j, n, _ in self.wire:
            if n:
                items.extend(values[j][:n])
            else:
                items.append(values[j])
        signing = mav.signing
        seq = mav.seq
        mav.seq = (seq + 1) & 0xFF
        if not signing.sign_outgoing:
            return self.packet(seq, mav.srcSystem, mav.srcComponent, tuple(items))
        payload = self.pack(*items).rstrip(b"\0") or b"\0"  # MAVLink 2 drops trailing zeros
        header = _HEADER.pack(
            len(payload), IFLAG_SIGNED, 0, seq, mav.srcSystem, mav.srcComponent, self.id_lo, self.id_hi
        )
        body = header + payload
        crc = mcrf4xx(body + self.extra)
        return sign_packet(signing, b"\xfd" + body + _CRC.pack(crc))

    def packet(self, seq: int, sysid: int, compid: int, items: tuple) -> bytes:
        """One unsigned packet of the struct's items (wire order, arrays spread out) with sequence number seq
        (the caller advances the MAVLink object's): one struct call and one CRC call."""
        body = self.body.pack(self.size, 0, 0, seq, sysid, compid, self.id_lo, self.id_hi, *items)
        return finish_packet(body, self.extra)

    def short_body(self, payload_format: str) -> struct.Struct:
        """A struct of the header after the magic and a payload that always ends before the full one does
        (e.g. a char field whose text always has the same length, ending in a non-zero byte): its length byte
        is its own size, and `finish_packet` of what it packs is the packet MAVLink 2 sends (trailing zeros
        dropped). Items are passed one by one (no tuple, no star call: the frame path's cheapest call)."""
        return struct.Struct(_HEADER.format + payload_format.lstrip("<=!"))

    def decode(self, packet: bytes, plen: int) -> tuple:
        """The light tuple of one checked packet whose payload is plen bytes (zero-truncated or not)."""
        if plen < self.size:
            f = self.unpack(packet[HEADER_LEN:-2] + bytes(self.size - plen))
        else:
            f = self.unpack_from(packet, HEADER_LEN)
        if self.plain:
            return _tuple_new(self.light, f)
        texts_at = self.texts_at
        if texts_at is not None:  # e.g. NAMED_VALUE_FLOAT: one item per field, the name as text
            items = list(f)
            for k in texts_at:
                items[k] = _text(items[k])
            return _tuple_new(self.light, items)
        fields: list[Any] = []
        k = 0
        for _, n, char in self.wire:
            if char:
                fields.append(_text(f[k]))
                k += 1
            elif n:
                fields.append(list(f[k : k + n]))
                k += n
            else:
                fields.append(f[k])
                k += 1
        return _tuple_new(self.light, fields)


class FastCodec:
    """Encodes and parses the given message types of one pymavlink MAVLink object (its ids and sequence)."""

    def __init__(self, mav: mavlink.MAVLink, classes: Iterable[MessageClass]) -> None:
        self.mav = mav
        self.bad = 0  #: packets that could not be decoded (bad checksum, unknown id, garbage)
        self.refused = 0  #: packets a keyed link dropped: unsigned, wrongly signed or replayed
        self._encoders: dict[type, Encoder] = {}
        self._decoders: dict[int, MessageCodec] = {}
        self._packers: dict[type, MessageCodec | None] = {}  #: message objects' types packed so far, by type
        for cls in classes:
            codec = MessageCodec(cls)
            self._encoders[cls] = partial(codec.encode, mav)
            self._decoders[cls.id] = codec

    def has(self, msg_id: int) -> bool:
        """Whether the codec was given the message type of id msg_id."""
        return msg_id in self._decoders

    def message_codec(self, cls: MessageClass) -> MessageCodec | None:
        """The codec of one of the given types (None for others)."""
        return self._decoders.get(cls.id)

    def encoder(self, cls: MessageClass) -> Encoder:
        """The function making one packet of cls from its fields in pymavlink's constructor order, char
        fields as bytes (each call advances seq); pymavlink packs types not given to the codec."""
        return self._encoders.get(cls) or partial(self._pymavlink_packet, cls)

    def encode(self, cls: MessageClass, *values: Any) -> bytes:
        """One packet of cls from its fields in pymavlink's constructor order (see `encoder`)."""
        return self.encoder(cls)(*values)

    def pack_message(self, msg: mavlink.MAVLink_message) -> bytes:
        """One packet of a pymavlink message object (advances seq, signs if set): the bytes its pack() makes,
        from one struct call and one CRC call on an unsigned link (a `MessageCodec` per type, made at its
        first message), by pymavlink on a signing one. A value out of its field's range raises (struct.error;
        pymavlink's raises too)."""
        mav = self.mav
        if mav.signing.sign_outgoing:
            return pymavlink_packet(mav, msg)
        cls = type(msg)
        packers = self._packers
        if cls in packers:
            codec = packers[cls]
        else:  # the first of its type: a codec if pymavlink's definition gives one
            codec = packers[cls] = _message_codec_or_none(cls)
        if codec is None:
            return pymavlink_packet(mav, msg)
        items = codec.items_of(msg)
        seq = mav.seq
        buf = codec.packet(seq, mav.srcSystem, mav.srcComponent, items)
        mav.seq = (seq + 1) & 0xFF
        return buf

    def _pymavlink_packet(self, cls: MessageClass, *values: Any) -> bytes:
        return self.pack_message(cls(*values))

    def parse(self, data: bytes) -> tuple[list, list[bytes]]:
        """Decodable messages in one datagram and the raw bytes of each; other packets go through pymavlink.
        When the MAVLink object has a signing key, packets of the codec's types must be signed (a good
        signature, a new timestamp) or allowed unsigned; the others are counted in `refused`."""
        msgs: list = []
        raws: list[bytes] = []
        decoders, unpack_header = self._decoders, _PEEK.unpack_from
        keyed = self.mav.signing.secret_key is not None
        i, n = 0, len(data)
        while i < n:
            try:
                magic, plen, flags, id_lo, id_hi = unpack_header(data, i)
            except struct.error:  # less than a header left
                magic = None
            if magic != MAGIC_V2:
                self._slow(data[i:], msgs, raws)
                break
            end = i + HEADER_LEN + plen + 2
            known = decoders.get(id_lo | id_hi << 16)
            if known is None or flags or end > n or keyed:
                end = min(end + (SIGNATURE_LEN if flags & IFLAG_SIGNED else 0), n)
                if keyed and known is not None:
                    self._keyed(data[i:end], known, plen, flags, msgs, raws)
                else:
                    self._slow(data[i:end], msgs, raws)
                i = end
                continue
            packet = data[i:end]
            i = end
            if mcrf4xx(packet[1:-2] + known.extra) != packet[-2] | packet[-1] << 8:
                self._slow(packet, msgs, raws)  # pymavlink reports the bad checksum its way
                continue
            msgs.append(known.decode(packet, plen))
            raws.append(packet)
        return msgs, raws

    def _keyed(self, packet: bytes, known: MessageCodec, plen: int, flags: int, msgs: list, raws: list[bytes]) -> None:
        """One packet of a codec type on a keyed link: decoded if signed and verified, or if its type may
        travel unsigned; else counted in `refused`."""
        mav = self.mav
        body_len = HEADER_LEN + plen + 2
        signed = flags == IFLAG_SIGNED and len(packet) == body_len + SIGNATURE_LEN
        if (flags and not signed) or len(packet) < body_len:
            self._slow(packet, msgs, raws)  # damaged or unknown flags: pymavlink's verdict
            return
        body = packet[:body_len]
        if mcrf4xx(body[1:-2] + known.extra) != body[-2] | body[-1] << 8:
            self.bad += 1
            return
        ok = mav.check_signature(packet, packet[5], packet[6]) if signed else False
        if not ok:
            allow = mav.signing.allow_unsigned_callback
            if allow is None or not allow(mav, known.cls.id):
                self.refused += 1
                return
        msgs.append(known.decode(body, plen))
        raws.append(packet)

    def drop_partial(self) -> bool:
        """Forget a packet the last datagram left unfinished in pymavlink's buffer; True if there was one."""
        mav = self.mav
        if not mav.buf_len():
            return False
        mav.buf, mav.buf_index, mav.expected_length = bytearray(), 0, mavlink.HEADER_LEN_V1 + 2
        return True

    def _slow(self, chunk: bytes, msgs: list, raws: list[bytes]) -> None:
        """Parse chunk with pymavlink, counting what it cannot decode in `bad` (raises MAVError on bad
        data when the MAVLink object is not robust)."""
        for m in self.mav.parse_buffer(chunk) or ():
            kind = m.get_type()
            if kind == "BAD_DATA" and m.reason == "Invalid signature":
                self.refused += 1
            elif kind == "BAD_DATA" or kind.startswith("UNKNOWN_"):
                self.bad += 1
            else:
                msgs.append(m)
                raws.append(bytes(m.get_msgbuf()))


def finish_packet(body: bytes, extra: bytes) -> bytes:
    """The unsigned MAVLink 2 packet of a packed header-and-payload (`MessageCodec.body` or `short_body`):
    trailing zeros of the payload dropped (at least one byte stays), the magic in front, the CRC (with the
    type's CRC_EXTRA) behind."""
    if body[-1] == 0:  # MAVLink 2 drops trailing zeros (at least one payload byte stays)
        payload = body[BODY_HEADER_LEN:].rstrip(b"\0") or b"\0"
        body = bytes((len(payload),)) + body[1:BODY_HEADER_LEN] + payload
    crc = crc_accumulate(_crc16(body), extra[0])
    return b"\xfd" + body + _BYTES[crc & 0xFF] + _BYTES[crc >> 8]  # the CRC little-endian


_crc16: Final = mcrf4xx  #: bound once (a module constant: no global lookup per call)
_BYTES: Final = tuple(bytes((i,)) for i in range(256))  #: each byte value as a bytes object


def crc_accumulate(crc: int, byte: int) -> int:
    """MAVLink's CRC (X.25 / MCRF4XX) carried on over one more byte (a message's CRC_EXTRA): the CRC of
    a packet without concatenating its bytes and the extra byte first."""
    tmp = (byte ^ crc) & 0xFF
    tmp = (tmp ^ (tmp << 4)) & 0xFF
    return ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF


_TEXTS: dict[bytes, str] = {}  #: char fields decoded so far (the few names a link repeats every frame)
_TEXTS_MAX = 256  #: at most this many kept: a stranger's names can't grow it without bound


def _text(raw: bytes) -> str:
    """A char[n] field as pymavlink gives it: up to the first NUL."""
    text = _TEXTS.get(raw)
    if text is None:
        text = raw.split(b"\0", 1)[0].decode("ascii", "replace")
        if len(_TEXTS) < _TEXTS_MAX:
            _TEXTS[raw] = text
    return text
