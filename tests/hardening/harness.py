"""Hardening harness: the real autopilot against a scripted simulator (frames we write ourselves), the real
simulator + autopilot pair, and a raw pymavlink ground station."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as M

from common.link.fast_codec import FastCodec
from common.link.sim_link import SIM_LINK_MESSAGES, FrameEncoder, make_mavlink
from common.ports import SIM_BASE


def _raw_client_class():
    """tests/autopilot's raw pymavlink ground station (loaded under its own name: both folders have a conftest)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "autopilot_tests_conftest", Path(__file__).parents[1] / "autopilot" / "conftest.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.Client


Client = _raw_client_class()

CHILD_ENV = dict(os.environ, PYTHONUNBUFFERED="1")


class State:
    """What a scripted frame says: world ENU position (m), velocity (m/s), attitude and swing (rad)."""

    def __init__(self, pos=(0.0, 0.0, 0.15), vel=(0.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0), swing=(0.0, 0.0)):
        self.pos, self.vel, self.euler, self.swing = pos, vel, euler, swing
        self.cable_length, self.tension = 1.0, 0.0

    def sensors(self):
        return self.pos, self.vel, self.euler, (0.0, 0.0, 0.0), self.swing


class FakeSim:
    """The simulator's side of the link, scripted: send a frame, read the HIL_ACTUATOR_CONTROLS answers."""

    def __init__(self, instance: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", SIM_BASE + instance))
        self.sock.settimeout(0.05)
        self.encoder = FrameEncoder(FastCodec(make_mavlink(instance), SIM_LINK_MESSAGES), 20_000)
        self.mav = M.MAVLink(None, 1 + instance, 51)
        self.mav.robust_parsing = True
        self.autopilot: tuple[str, int] | None = None
        self.answers: list = []  # every HIL_ACTUATOR_CONTROLS, in order
        self.t_us = 0

    def wait_autopilot(self, timeout: float = 30.0) -> None:
        """Until the autopilot's first datagram (its heartbeats go to the simulator port)."""
        end = time.monotonic() + timeout
        while self.autopilot is None and time.monotonic() < end:
            self.pump()
        assert self.autopilot is not None, "the autopilot never sent anything to the simulator port"

    def pump(self) -> None:
        """Read what waits (up to the socket timeout)."""
        try:
            data, addr = self.sock.recvfrom(65535)
        except TimeoutError:
            return
        self.autopilot = self.autopilot or addr
        for m in self.mav.parse_buffer(data) or []:
            if m.get_type() == "HIL_ACTUATOR_CONTROLS":
                self.answers.append(m)

    def send_raw(self, data: bytes) -> None:
        assert self.autopilot is not None
        self.sock.sendto(data, self.autopilot)

    def frame(self, state: State, t_us: int | None = None, timeout: float = 5.0) -> object | None:
        """Send the frame of state at t_us (default: the next 1 ms step); its answer, or None."""
        self.t_us = self.t_us + 1000 if t_us is None else t_us
        want = self.t_us
        self.send_raw(self.encoder.encode(want, state))
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for m in self.answers:
                if m.time_usec == want:
                    self.answers.clear()
                    return m
            self.pump()
        return None

    def run(self, state: State, seconds: float, every=None) -> object | None:
        """Step seconds of 1 ms frames in lockstep; every(k) between frames; the last answer."""
        last = None
        for k in range(round(seconds * 1000)):
            last = self.frame(state)
            assert last is not None, f"no answer to the frame at {self.t_us} us"
            if every is not None:
                every(k)
        return last

    def close(self) -> None:
        self.sock.close()


class Autopilot:
    """`python -m autopilot` on its own instance, files in folder; a Client on its GCS link."""

    def __init__(self, folder: Path, instance: int, *args: str) -> None:
        self.folder, self.i = folder, instance
        self.gcs_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.gcs_sock.bind(("127.0.0.1", 0))
        self.client = Client(instance, self.gcs_sock)
        self.log_path = folder / f"autopilot-{instance}.log"
        self.args = args
        self.proc: subprocess.Popen | None = None
        self.start()

    def start(self) -> None:
        port = self.gcs_sock.getsockname()[1]
        self._log = open(self.log_path, "a")
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "autopilot",
                "--instance",
                str(self.i),
                "--gcs-remote",
                f"127.0.0.1:{port}",
                "--tlog",
                str(self.folder / "ap.tlog"),
                "--param-file",
                str(self.folder / "params.json"),
                "--mission-file",
                str(self.folder / "mission.json"),
                *self.args,
            ],
            stdout=self._log,
            stderr=subprocess.STDOUT,
            env=CHILD_ENV,
        )

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def log(self) -> str:
        return self.log_path.read_text()

    def stop(self, kill: bool = False) -> int:
        assert self.proc is not None
        if self.proc.poll() is None:
            (self.proc.kill if kill else self.proc.terminate)()
        try:
            code = self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            code = self.proc.wait(10)
        self._log.close()
        return code

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.stop()
        self.gcs_sock.close()


def said(client: Client) -> str:
    """Every STATUSTEXT the client got, joined (long texts come in 50-character chunks)."""
    return "".join(client.texts)
