"""A MAVLink channel: one transport, one pymavlink MAVLink object (encode, parse, later signing), a tlog."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from common.link.fast_codec import FastCodec
from common.link.router import Message, Router
from common.link.tlog import TlogWriter
from common.link.transport import Transport


class MavChannel:
    """Encodes and sends, receives and parses MAVLink 2 on one transport; routes what it parses."""

    def __init__(
        self,
        name: str,
        transport: Transport,
        sysid: int,
        compid: int,
        tlog: TlogWriter | None = None,
        robust: bool = True,
        fast: Iterable[type] = (),
    ) -> None:
        """robust: resynchronise inside a datagram after garbage (pymavlink's robust parsing, ~35%
        slower); False drops the rest of a datagram at the first bad packet (a trusted link).
        fast: message classes encoded and decoded by `FastCodec` (decoded as light tuples)."""
        self.name = name
        self.transport = transport
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = robust
        self.codec = FastCodec(self.mav, fast)
        self.router = Router()
        self.tlog = tlog
        self.time_us = 0  #: stamp for the tlog, us (the autopilot's clock)
        self.bad_packets = 0

    def parse(self, data: bytes) -> list[Message]:
        """Messages in one datagram; undecodable bytes are counted in bad_packets and skipped."""
        codec = self.codec
        bad = codec.bad
        try:
            msgs, raws = codec.parse(data)
        except mavlink.MAVError:
            self.bad_packets += 1
            codec.drop_partial()
            return []
        self.bad_packets += codec.bad - bad
        if self.tlog is not None and raws:
            self.tlog.write(self.time_us, raws)
        return msgs

    def pack(self, msgs: list[Message]) -> bytes:
        """Encode pymavlink messages into one datagram (each advances the sequence number)."""
        bufs = [self.codec.pack_message(m) for m in msgs]
        if self.tlog is not None and bufs:
            self.tlog.write(self.time_us, bufs)
        return b"".join(bufs)

    def encode(self, cls: type, *values: Any) -> bytes:
        """One packet of a `fast` message class from its fields in pymavlink's constructor order (logged)."""
        buf = self.codec.encode(cls, *values)
        if self.tlog is not None:
            self.tlog.write(self.time_us, (buf,))
        return buf

    def send(self, msgs: list[Message]) -> None:
        """Encode messages and send them as one datagram."""
        if msgs:
            self.transport.send(self.pack(msgs))

    def receive(self) -> list[Message]:
        """Parse everything waiting on the transport."""
        out: list[Message] = []
        for data, _addr in self.transport.recv():
            out.extend(self.parse(data))
        return out
