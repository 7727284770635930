"""MAVProxy (mavproxy.py from PyPI, driven through its stdin) flies the real processes unchanged: its
parameter fetch completes, it loads a QGC WPL 110 mission with the home line as item 0, sets
AUTO.MISSION, arms, and the vehicle takes off and reaches every waypoint, the last one included."""

from __future__ import annotations

import csv
import math
import queue
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from autopilot.param_binding import register_gains
from autopilot.params import ParamStore
from common.geo import DEFAULT_HOME, local_to_global
from qspse.stack import child_env

#: the script pip installed beside this interpreter (a venv's or pyenv's bin), else on PATH
MAVPROXY = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent)) or shutil.which("mavproxy.py")
pytestmark = pytest.mark.skipif(MAVPROXY is None, reason="mavproxy.py (pip install MAVProxy) is not installed")

SPEED = "4"  #: lockstep speed: MAVProxy's FTP, parameter and mission retries are wall time
ALT = 3.0  #: m above home, every item
WAYPOINTS = ((10.0, 0.0), (10.0, 10.0), (0.0, 10.0))  #: (north, east) m from home
ACCEPT = 1.0  #: m, each waypoint's acceptance radius (param2); the vehicle must pass within it (3-D)
WAIT = 180.0  #: wall s for each MAVProxy step: generous, a loaded machine must not fail it; a pass takes far less


def wpl_file(path: Path) -> Path:
    """A QGC WPL 110 mission as MAVProxy writes one: home (GLOBAL, AMSL) as item 0, takeoff, the waypoints."""
    rows = [
        f"0\t1\t0\t16\t0\t0\t0\t0\t{DEFAULT_HOME.lat_deg:.7f}\t{DEFAULT_HOME.lon_deg:.7f}\t{DEFAULT_HOME.alt_m:.2f}\t1",
        f"1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t{ALT:.2f}\t1",
    ]
    for k, (n, e) in enumerate(WAYPOINTS, start=2):
        lat, lon, _ = local_to_global(e, n, 0.0, DEFAULT_HOME)
        rows.append(f"{k}\t0\t3\t16\t0\t{ACCEPT}\t0\t0\t{lat:.7f}\t{lon:.7f}\t{ALT:.2f}\t1")
    path.write_text("QGC WPL 110\n" + "\n".join(rows) + "\n")
    return path


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 nobody holds now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class MavProxy:
    """mavproxy.py as a child process: commands on its stdin, its output lines read on a thread."""

    def __init__(self, port: int, folder: Path) -> None:
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        self.proc = subprocess.Popen(
            [MAVPROXY, f"--master=udpin:127.0.0.1:{port}", f"--state-basedir={folder}"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            cwd=folder,
            env=child_env(),  # else its output into the pipe is block-buffered and no line arrives in time
        )
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def send(self, command: str) -> None:
        """Type one command."""
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout: float, stack) -> re.Match:
        """Wait (wall s) for an output line matching the regex; fail with the output so far."""
        end = time.monotonic() + timeout
        rx = re.compile(pattern)
        while time.monotonic() < end:
            stack.check()
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                continue
            self.seen.append(line)
            m = rx.search(line)
            if m:
                return m
        raise AssertionError(f"MAVProxy never printed /{pattern}/; it printed:\n" + "\n".join(self.seen[-40:]))

    def close(self) -> None:
        """End of input ends MAVProxy; killed if it lingers."""
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=15)
        except (subprocess.TimeoutExpired, BrokenPipeError):
            self.proc.kill()
            self.proc.wait()


def truth(stack) -> list[tuple[float, float, float]]:
    """Simulator ground truth so far: quadrotor positions, world ENU m."""
    if not stack.truth.exists():
        return []
    with open(stack.truth) as f:
        return [(float(r["x"]), float(r["y"]), float(r["z"])) for r in csv.DictReader(f) if None not in r.values()]


def closest(points, target) -> float:
    """Closest approach of a track to a point, m."""
    return min((math.dist(p, target) for p in points), default=math.inf)


def test_mavproxy_fetches_params_loads_wpl_and_flies_the_mission(make_stack, tmp_path):
    port = free_udp_port()
    stack = make_stack(SPEED, ("--gcs-remote", f"127.0.0.1:{port}"))
    store = ParamStore()
    register_gains(store)
    targets = [(e, n, ALT) for n, e in WAYPOINTS]
    mp = MavProxy(port, tmp_path)
    try:
        mp.expect(r"Detected vehicle", WAIT, stack)
        fetched = mp.expect(r"Received (\d+) parameters", WAIT, stack)
        assert int(fetched.group(1)) == len(store)  # the whole list, without a MAVFTP wait (answered NAK at once)
        uploaded = wpl_file(tmp_path / "square.waypoints")
        mp.send(f"wp load {uploaded}")
        mp.expect(r"MISSION_ACK: TYPE_MISSION: ACCEPTED", WAIT, stack)
        # `mode MISSION` fails inside MAVProxy 1.8.75 for PX4 vehicles (pymavlink's px4_map gives a tuple to
        # command_long_send); its `long` command sends the same DO_SET_MODE PX4 expects: custom, AUTO, MISSION
        mp.send("long DO_SET_MODE 1 4 4")
        mp.expect(r"Mode: AUTO\.MISSION", WAIT, stack)
        mp.send("arm throttle")
        mp.expect(r"^ARMED", WAIT, stack)
        end = time.monotonic() + 600  # wall: a generous bound; the loop ends when it gets there
        while closest(truth(stack)[-200:], targets[-1]) > ACCEPT and time.monotonic() < end:
            stack.check()
            time.sleep(0.5)
        track = truth(stack)
        mp.send("wp list")
        downloaded = Path(mp.expect(r"Saved 5 waypoints to (\S+)", WAIT, stack).group(1))
    finally:
        mp.close()
    misses = [closest(track, t) for t in targets]
    assert max(misses) < ACCEPT, f"closest approach to each waypoint, m: {misses}"
    assert max(z for _, _, z in track) > ALT - 0.5  # it took off
    assert any("AP: Mission of 5 items accepted" in line for line in mp.seen)
    down, up = wpl_rows(downloaded), wpl_rows(uploaded)
    assert len(down) == len(up) == 5 and all(d == pytest.approx(u, abs=1e-6) for d, u in zip(down, up))  # home too


def wpl_rows(path: Path) -> list[list[float]]:
    """(frame, command, p1..p4, lat, lon, alt) of each item of a QGC WPL 110 file."""
    rows = [line.split() for line in path.read_text().splitlines()[1:] if line.strip()]
    return [[float(v) for v in row[2:11]] for row in rows]
