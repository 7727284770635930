"""A MAVLink channel: one transport, one pymavlink MAVLink object (encode, parse, signing), a tlog.

Receiving (`receive_datagram`): a datagram's messages are parsed (a keyed channel drops what is
not correctly signed, see `common.link.signing`), its source is told to the transport (partner
or secondary peer, see `common.link.transport`) and remembered as `sender` while its messages
are handled. Sending: `send` streams to the transport's destinations, `reply` answers `sender`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from common.link.fast_codec import FastCodec
from common.link.router import Message, Router
from common.link.signing import Signer, StreamMemory, unsign
from common.link.tlog import TlogWriter
from common.link.transport import Address, Transport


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
        self.sysid, self.compid = sysid, compid  #: the MAVLink object's ids (read without its attributes)
        self.mav.robust_parsing = robust
        self.codec = FastCodec(self.mav, fast)
        self.router = Router(sysid, compid)
        self.tlog = tlog
        self.time_us = 0  #: stamp for the tlog, us (the autopilot's clock)
        self.bad_packets = 0
        self.signer: Signer | None = None
        self.sender: Address | None = None  #: source of the datagram being handled (None: the partner)
        #: whether that datagram is authenticated: a correctly signed message in it, or the channel unkeyed
        #: (False: only HEARTBEAT / RADIO_STATUS let through unsigned; e.g. not proof of a live ground station)
        self.sender_trusted = True

    def set_key(
        self, key: bytes | None, link_id: int = 0, timestamp: int = 0, memory: StreamMemory | None = None
    ) -> None:
        """Sign and verify with a 32-byte key from now on (None: unkeyed, everything accepted);
        link_id: this channel's id in its signatures; timestamp: one to start after (10 us units);
        memory: the incoming streams' last timestamps (see `StreamMemory`; default: this channel's own)."""
        if key is None:
            unsign(self.mav)
            self.signer = None
        else:
            self.signer = Signer(self.mav, key, link_id, timestamp, memory=memory)

    @property
    def refused_packets(self) -> int:
        """Packets dropped because the channel is keyed: unsigned, wrongly signed or replayed."""
        return self.codec.refused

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

    def receive_datagram(self, data: bytes, addr: Address | None, now: float) -> list[Message]:
        """The messages of one datagram from addr at wall time now (s); addr becomes `sender`, and
        the transport hears of it if the datagram held MAVLink the channel accepts (on a keyed channel
        only a correctly signed message can make it the partner; an allowed unsigned one a peer)."""
        signer = self.signer
        verified = signer.verified if signer is not None else 0
        msgs = self.parse(data)
        self.sender = addr
        self.sender_trusted = trusted = signer is None or signer.verified > verified
        if msgs and addr is not None:
            self.transport.heard(addr, now, trusted)
        return msgs

    def send_to(self, msgs: list[Message], addr: Address | None) -> None:
        """Encode messages and send them as one datagram to addr only (None: the stream's destinations)."""
        if msgs:
            if addr is None:
                self.transport.send(self.pack(msgs))
            else:
                self.transport.send_to(self.pack(msgs), addr)

    def reply(self, msgs: list[Message]) -> None:
        """Encode messages and send them as one datagram to `sender` (the stream's destinations if None)."""
        self.send_to(msgs, self.sender)

    def receive(self, now: float = 0.0) -> list[Message]:
        """Parse everything waiting on the transport (now: wall time, s, for the peers it hears)."""
        out: list[Message] = []
        for data, addr in self.transport.recv():
            out.extend(self.receive_datagram(data, addr, now))
        return out
