"""Link layer: channel encode/parse through a transport, routing, tlog readable by pymavlink."""

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as M

from common.link.channel import MavChannel
from common.link.tlog import TlogWriter
from common.link.transport import UdpTransport


class Echo:
    msg_types = ("PING",)

    def handle(self, msg, now):
        return [M.MAVLink_ping_message(int(now * 1e6), msg.seq, msg.get_srcSystem(), msg.get_srcComponent())]


def test_udp_channel_routes_and_answers_last_sender(tmp_path):
    tlog = TlogWriter(open(tmp_path / "x.tlog", "wb"))
    a = MavChannel("a", UdpTransport(("127.0.0.1", 0)), 1, 1, tlog)
    b = MavChannel("b", UdpTransport(("127.0.0.1", 0), a.transport.local), 255, 190)
    a.router.add(Echo())
    try:
        a.time_us = 7_000_000
        b.send([M.MAVLink_ping_message(1, 42, 0, 0)])
        import select

        select.select([a.transport.fileno()], [], [], 2.0)
        msgs = a.receive()
        assert [m.get_type() for m in msgs] == ["PING"] and a.transport.peer == b.transport.local
        a.send(a.router.dispatch(msgs[0], 7.0))
        a.send([])  # nothing to send: no datagram
        a.transport.send(b"\xfd\x09garbage")  # malformed bytes
        select.select([b.transport.fileno()], [], [], 2.0)
        got = []
        for _ in range(20):
            got += b.receive()
            if got:
                break
            select.select([b.transport.fileno()], [], [], 0.1)
        assert got[0].get_type() == "PING" and got[0].seq == 42 and got[0].target_system == 255
    finally:
        a.transport.close()
        b.transport.close()
        tlog.close()
    log = mavutil.mavlink_connection(str(tmp_path / "x.tlog"))
    m1, m2 = log.recv_match(), log.recv_match()
    assert m1.get_type() == "PING" and m2.get_type() == "PING"
    assert abs(m1._timestamp - 7.0) < 1e-9  # stamped with the autopilot's clock


def test_bad_bytes_are_counted_not_raised():
    ch = MavChannel("x", UdpTransport(("127.0.0.1", 0)), 1, 1)
    try:
        good = M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(M.MAVLink(None, 255, 190))
        msgs = ch.parse(b"garbage!!" + good)
        assert [m.get_type() for m in msgs] == ["HEARTBEAT"] and ch.bad_packets >= 1
    finally:
        ch.transport.close()


def test_fast_parsing_drops_a_bad_datagram_and_recovers():
    ch = MavChannel("sim", UdpTransport(("127.0.0.1", 0)), 1, 1, robust=False)
    try:
        mav = M.MAVLink(None, 2, 51)
        good = M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mav)
        bad = bytearray(M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mav))
        bad[-1] ^= 0xFF  # CRC broken
        assert ch.parse(bytes(bad)) == [] and ch.bad_packets == 1
        assert [m.get_type() for m in ch.parse(good + good)] == ["HEARTBEAT", "HEARTBEAT"]
    finally:
        ch.transport.close()
