"""Process fixtures: the real `python -m sitl` and `python -m autopilot`, and a raw pymavlink client."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import pytest
from pymavlink.dialects.v20 import common as M

from qspse.stack import child_env, free_instance


class Client:
    """A ground station that knows nothing of our code: a UDP socket and pymavlink's codec."""

    def __init__(self, instance: int, sock: socket.socket) -> None:
        self.i, self.sysid = instance, 1 + instance
        self.sock = sock
        self.sock.settimeout(0.02)
        self.mav = M.MAVLink(None, 255, 190)
        self.mav.robust_parsing = True
        self.dst = ("127.0.0.1", 18570 + instance)
        self.last: dict[str, object] = {}
        self.texts: list[str] = []
        self.log: list[object] = []  # every message, in order
        self.sim_t = 0.0

    def send(self, msg) -> None:
        self.sock.sendto(msg.pack(self.mav), self.dst)

    def pump(self, seconds: float = 0.05) -> None:
        """Read for `seconds` of wall time."""
        end = time.monotonic() + seconds
        while True:
            try:
                data, _ = self.sock.recvfrom(65535)
            except TimeoutError:
                data = None
            if data:
                for m in self.mav.parse_buffer(data) or []:
                    kind = m.get_type()
                    self.last[kind] = m
                    self.log.append(m)
                    if kind == "STATUSTEXT":
                        self.texts.append(m.text)
                    if hasattr(m, "time_boot_ms"):
                        self.sim_t = max(self.sim_t, m.time_boot_ms * 1e-3)
            if time.monotonic() >= end:
                return

    def wait(self, pred, timeout: float = 30.0, every=None) -> bool:
        """Pump until pred() holds (wall timeout); every() is called each round (e.g. a setpoint stream)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if every:
                every()
            self.pump(0.02)
            if pred():
                return True
        return False

    def command(self, command: int, *params: float, every=None) -> int:
        """COMMAND_LONG with retries until its COMMAND_ACK; returns the result."""
        p = tuple(params) + (0.0,) * (7 - len(params))
        for confirmation in range(5):
            self.last.pop("COMMAND_ACK", None)
            self.send(M.MAVLink_command_long_message(self.sysid, 1, command, confirmation, *p))
            ok = self.wait(
                lambda: "COMMAND_ACK" in self.last and self.last["COMMAND_ACK"].command == command,
                timeout=1.0,
                every=every,
            )
            if ok:
                return self.last["COMMAND_ACK"].result
        raise TimeoutError(f"no ACK for command {command}")

    @property
    def mode(self) -> int:
        return self.last["HEARTBEAT"].custom_mode

    @property
    def armed(self) -> bool:
        return bool(self.last["HEARTBEAT"].base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)

    def enu(self) -> tuple[float, float, float]:
        p = self.last["LOCAL_POSITION_NED"]
        return (p.y, p.x, -p.z)

    def run_sim(self, seconds: float, every=None, timeout: float = 60.0) -> None:
        """Pump until `seconds` of simulated time have passed."""
        t_end = self.sim_t + seconds
        assert self.wait(lambda: self.sim_t >= t_end, timeout=timeout, every=every)


@pytest.fixture
def stack(tmp_path):
    """Simulator (ground start, lockstep at max speed) + autopilot streaming to a raw client."""
    i = free_instance()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    port = sock.getsockname()[1]
    env = child_env()
    logs = [open(tmp_path / n, "w") for n in ("sim.log", "ap.log")]
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "sitl", "--instance", str(i), "--speed", "max"],
            stderr=logs[0],
            stdout=logs[0],
            env=env,
        ),
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "autopilot",
                "--instance",
                str(i),
                "--gcs-remote",
                f"127.0.0.1:{port}",
                "--tlog",
                str(tmp_path / "ap.tlog"),
            ],
            stderr=logs[1],
            stdout=logs[1],
            env=env,
        ),
    ]
    client = Client(i, sock)
    try:
        assert client.wait(lambda: "LOCAL_POSITION_NED" in client.last and "HEARTBEAT" in client.last, 20.0), (
            tmp_path / "ap.log"
        ).read_text()
        yield client
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
        for f in logs:
            f.close()
        sock.close()
