"""UdpTransport's peers and budgets on an explicit clock (no packets leave: sends go to a fake socket)."""

from __future__ import annotations

import math
import socket
import time

from common.link.transport import MAX_PEERS, PEER_TIMEOUT_S, LinkBudget, UdpTransport

REMOTE, GCS, STRANGER = ("127.0.0.1", 14550), ("127.0.0.1", 40001), ("127.0.0.1", 40002)


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


class _Socket:
    def __init__(self) -> None:
        self.sent: list[tuple[bytes, tuple[str, int]]] = []

    def sendto(self, data: bytes, addr) -> None:
        self.sent.append((data, addr))

    def to(self, addr) -> int:
        return sum(1 for _, a in self.sent if a == addr)


def _transport(timeout: float = 5.0, **kw):
    clock = _Clock()
    t = UdpTransport(("127.0.0.1", 0), REMOTE, timeout, clock=clock, **kw)
    t.sock.close()
    t.sock = _Socket()  # type: ignore[assignment]
    return t, clock


def test_the_first_talker_is_the_partner_and_a_stranger_only_a_peer():
    t, clock = _transport()
    t.send(b"a")
    t.heard(GCS, clock.t)
    t.heard(STRANGER, clock.t)
    t.send(b"b")
    assert t.peer == GCS and t.sock.to(REMOTE) == 1 and t.sock.to(GCS) == 1 and t.sock.to(STRANGER) == 1
    clock.t += PEER_TIMEOUT_S + 0.1
    t.heard(GCS, clock.t)
    t.send(b"c")
    assert t.sock.to(STRANGER) == 1 and t.sock.to(GCS) == 2  # the silent stranger is dropped


def test_a_silent_partner_is_replaced_after_the_timeout_only():
    t, clock = _transport(timeout=5.0)
    t.heard(GCS, clock.t)
    clock.t += 4.0
    t.heard(STRANGER, clock.t)
    assert t.peer == GCS
    clock.t += 1.5  # GCS silent 5.5 s
    t.heard(STRANGER, clock.t)
    assert t.peer == STRANGER and GCS not in t.peers


def test_never_retarget_as_px4_and_untrusted_never_partner():
    t, clock = _transport(timeout=math.inf)
    t.heard(GCS, clock.t, trusted=False)
    assert t.peer == REMOTE and GCS in t.peers
    t.heard(GCS, clock.t)
    clock.t += 1e6
    t.heard(STRANGER, clock.t)
    assert t.peer == GCS


def test_answers_go_to_the_asker_and_peers_are_capped():
    t, clock = _transport()
    t.heard(GCS, clock.t)
    t.send_to(b"ack", STRANGER)
    assert t.sock.sent == [(b"ack", STRANGER)]
    for k in range(MAX_PEERS + 3):
        clock.t += 0.01
        t.heard(("127.0.0.1", 50000 + k), clock.t)
    assert len(t.peers) == MAX_PEERS and ("127.0.0.1", 50000) not in t.peers


def test_the_stream_budget_drops_what_exceeds_it():
    budget = LinkBudget(datagrams_per_s=100.0, bytes_per_s=1e9)
    sent = sum(budget.take(10, 0.0) for _ in range(1000))
    assert sent == 25  # a burst of 0.25 s
    assert sum(budget.take(10, 1.0) for _ in range(1000)) == 25  # refilled up to the burst
    t, _clock = _transport(datagrams_per_s=100.0)
    for _ in range(100):
        t.send(b"x")
    assert t.sock.to(REMOTE) == 25 and t.over_budget == 75


def test_a_gone_destination_does_not_cost_the_others_their_datagrams():
    gone = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gone.bind(("127.0.0.1", 0))
    gone_addr = gone.getsockname()
    gone.close()  # its port now answers with ICMP port unreachable
    live = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    live.bind(("127.0.0.1", 0))
    live.settimeout(1.0)
    t = UdpTransport(("127.0.0.1", 0), gone_addr)
    t.heard(gone_addr, time.monotonic())
    t.heard(live.getsockname(), time.monotonic())
    try:
        for k in range(50):
            t.send(bytes([k]))
        got = set()
        live.settimeout(0.5)
        try:
            while len(got) < 50:
                got.add(live.recv(16)[0])
        except TimeoutError:
            pass
        assert len(got) == 50
    finally:
        t.close()
        live.close()
