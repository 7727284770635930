"""Byte transports under a MAVLink channel: the interface and its UDP implementation."""

from __future__ import annotations

import socket
from typing import Protocol

Address = tuple[str, int]


class Transport(Protocol):
    """Moves datagrams; knows the peer to send to (the one it last heard, or a default)."""

    def send(self, data: bytes) -> None:
        """Send one datagram to the current peer (dropped if there is none)."""

    def recv(self, limit: int = 0) -> list[tuple[bytes, Address]]:
        """The datagrams waiting now, at most limit of them (0: all; never blocks), with their sources."""

    def fileno(self) -> int:
        """A selectable descriptor that becomes readable when data waits."""

    def close(self) -> None:
        """Release the transport."""


class UdpTransport:
    """Non-blocking UDP socket bound to a local address; answers whoever talked to it last."""

    def __init__(self, local: Address, peer: Address | None = None, fixed_peer: bool = False) -> None:
        """local: address to bind (port 0: ephemeral); peer: where to send until someone talks to us;
        fixed_peer: accept datagrams from peer only and never re-learn it (a link to one known process)."""
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(local)
        self.sock.setblocking(False)
        self.peer = peer
        self.fixed_peer = fixed_peer and peer is not None
        self.sent_errors = 0  #: sends refused (nobody listening at the peer yet)
        self.strangers = 0  #: datagrams dropped because they came from another address (fixed_peer)

    @property
    def local(self) -> Address:
        """The bound address (with the real port when ephemeral)."""
        return self.sock.getsockname()

    def send(self, data: bytes) -> None:
        """Send one datagram to the current peer; a refused send is counted, not raised."""
        if self.peer is None:
            return
        try:
            self.sock.sendto(data, self.peer)
        except OSError:  # ICMP port unreachable from an earlier send, or buffer full
            self.sent_errors += 1

    def recv(self, limit: int = 0) -> list[tuple[bytes, Address]]:
        """Drain the socket (at most limit datagrams, 0: all); the last sender becomes the peer."""
        out: list[tuple[bytes, Address]] = []
        while not limit or len(out) < limit:
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:  # a late ICMP error for an earlier send
                continue
            if self.fixed_peer:
                if addr != self.peer:
                    self.strangers += 1
                    continue
            else:
                self.peer = addr
            out.append((data, addr))
        return out

    def fileno(self) -> int:
        """The socket's descriptor."""
        return self.sock.fileno()

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()
