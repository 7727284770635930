"""A MAVLink channel: one transport, one pymavlink MAVLink object (encode, parse, later signing), a tlog."""
from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from autopilot.link.router import Message, Router  # noqa: E402
from autopilot.link.tlog import TlogWriter  # noqa: E402
from autopilot.link.transport import Transport  # noqa: E402


class MavChannel:
    """Encodes and sends, receives and parses MAVLink 2 on one transport; routes what it parses."""

    def __init__(self, name: str, transport: Transport, sysid: int, compid: int,
                 tlog: TlogWriter | None = None, robust: bool = True) -> None:
        """robust: resynchronise inside a datagram after garbage (pymavlink's robust parsing, ~35%
        slower); False drops the rest of a datagram at the first bad packet (a trusted link)."""
        self.name = name
        self.transport = transport
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = robust
        self.router = Router()
        self.tlog = tlog
        self.time_us = 0  #: stamp for the tlog, us (the autopilot's clock)
        self.bad_packets = 0

    def parse(self, data: bytes) -> list[Message]:
        """Messages in one datagram; undecodable bytes are counted in bad_packets and skipped."""
        mav = self.mav
        try:
            msgs = mav.parse_buffer(data) or []
        except mavlink.MAVError:
            self.bad_packets += 1
            mav.buf, mav.buf_index, mav.expected_length = bytearray(), 0, mavlink.HEADER_LEN_V1 + 2
            return []
        good = []
        for m in msgs:
            kind = m.get_type()
            if kind == "BAD_DATA" or kind.startswith("UNKNOWN_"):
                self.bad_packets += 1
            else:
                good.append(m)
        if self.tlog is not None and good:
            self.tlog.write(self.time_us, [m.get_msgbuf() for m in good])
        return good

    def pack(self, msgs: list[Message]) -> bytes:
        """Encode messages into one datagram (advances the sequence number)."""
        mav = self.mav
        bufs = [m.pack(mav) for m in msgs]
        if self.tlog is not None and bufs:
            self.tlog.write(self.time_us, bufs)
        return b"".join(bufs)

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
