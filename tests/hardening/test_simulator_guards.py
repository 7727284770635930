"""The real simulator against a hostile autopilot side: NaN / inf / huge rotor commands, corrupted and random
bytes, and a stranger while the autopilot talks; it stays up, keeps stepping and keeps its autopilot."""

from __future__ import annotations

import math
import random
import socket
import subprocess
import sys

from harness import CHILD_ENV
from pymavlink.dialects.v20 import common as M

from qspse.stack import free_instance


class Peer:
    """An autopilot stand-in on the simulator link."""

    def __init__(self, instance: int) -> None:
        self.addr = ("127.0.0.1", 4560 + instance)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.mav = M.MAVLink(None, 1 + instance, 1)
        self.rx = M.MAVLink(None)
        self.rx.robust_parsing = True

    def frame(self, timeout: float = 5.0):
        self.sock.settimeout(timeout)
        try:
            data, _ = self.sock.recvfrom(4096)
        except TimeoutError:
            return None
        msgs = [m for m in self.rx.parse_buffer(data) or [] if m.get_type() == "LOCAL_POSITION_NED"]
        return msgs[-1] if msgs else None

    def controls(self, t_us: int, values: list[float]) -> bytes:
        return M.MAVLink_hil_actuator_controls_message(t_us, values + [0.0] * (16 - len(values)), 128, 0).pack(self.mav)

    def send(self, data: bytes) -> None:
        self.sock.sendto(data, self.addr)


def test_the_simulator_survives_hostile_rotor_commands_and_keeps_its_autopilot(tmp_path):
    i = free_instance()
    log = open(tmp_path / "sitl.log", "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl", "--instance", str(i), "--speed", "max"],
        stdout=log,
        stderr=subprocess.STDOUT,
        env=CHILD_ENV,
    )
    peer, stranger = Peer(i), Peer(i)
    rng = random.Random(7)
    try:
        frame = None
        for _ in range(100):  # greet until it answers (it binds a moment after start)
            peer.send(M.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(peer.mav))
            frame = peer.frame(timeout=0.1)
            if frame is not None:
                break
        assert frame is not None
        hostile = [math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 1e9]
        times = []
        for _k in range(300):
            t_us = frame.time_boot_ms * 1000
            good = peer.controls(t_us, [0.0] * 4)
            bad = peer.controls(t_us, [rng.choice(hostile) for _ in range(4)])
            corrupt = bytearray(good)
            corrupt[rng.randrange(len(corrupt))] ^= 0xFF
            stranger.send(peer.controls(t_us + 1000, [1.0] * 4))  # a stranger tries to fly it
            stranger.send(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200))))
            peer.send(rng.choice((bad, bytes(corrupt), good[: rng.randrange(len(good))], bad + good)))
            peer.send(good)  # the autopilot's real answer: the simulator steps on
            frame = peer.frame()
            while frame is not None and frame.time_boot_ms * 1000 <= t_us:  # a re-sent frame: the next one
                frame = peer.frame()
            assert frame is not None, "the simulator stopped answering"
            times.append(frame.time_boot_ms)
            assert abs(frame.z) < 0.2  # still on the ground: nobody flew it
        assert proc.poll() is None and times[-1] > times[0]
    finally:
        proc.terminate()
        proc.wait(10)
        log.close()
    text = (tmp_path / "sitl.log").read_text()
    assert "Traceback" not in text and "ignored: the autopilot is at" in text
