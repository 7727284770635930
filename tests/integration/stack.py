"""The three real processes on loopback: `python -m sitl`, `python -m autopilot`, `python -m gcs`."""
from __future__ import annotations

import csv
import math
import random
import socket
import subprocess
import sys
import time
from pathlib import Path

from gcs.telemetry import mode_name
from gcs.vehicle import Vehicle


def _free(port: int) -> bool:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(("127.0.0.1", port))
        return True
    except OSError:
        return False
    finally:
        s.close()


def free_instance() -> int:
    """An instance (100..179) whose simulator, GCS and API ports are free."""
    for i in random.sample(range(100, 180), 80):
        if all(_free(p) for p in (4560 + i, 18570 + i, 14580 + i, 14540 + i)):
            return i
    raise RuntimeError("no free instance")


class Stack:
    """Simulator and autopilot processes of one instance, logs in a folder; GCS commands as processes."""

    def __init__(self, folder: Path, sim_args: tuple[str, ...] = (), ap_args: tuple[str, ...] = ()) -> None:
        self.i = free_instance()
        self.folder = folder
        self.truth = folder / "truth.csv"
        self.procs: list[subprocess.Popen] = []
        self._logs = []
        self.spawn("sitl", "-m", "sitl", "--instance", str(self.i), "--truth-log", str(self.truth), *sim_args)
        self.spawn("autopilot", "-m", "autopilot", "--instance", str(self.i), *ap_args)
        self.gcs_url = f"udpout:127.0.0.1:{18570 + self.i}"
        self.api_url = f"udpout:127.0.0.1:{14580 + self.i}"

    def spawn(self, name: str, *argv: str) -> None:
        """Start `python argv...` with its output in <folder>/<name>.log; stopped by stop()."""
        log = open(self.folder / f"{name}.log", "w")
        self._logs.append(log)
        self.procs.append(subprocess.Popen([sys.executable, *argv], stdout=log, stderr=subprocess.STDOUT))

    def log(self, name: str) -> str:
        """What a process (sitl, autopilot) has written so far."""
        return (self.folder / f"{name}.log").read_text()

    def observer(self) -> Vehicle:
        """A GCS library client on the autopilot's API link (the CLI uses the GCS link)."""
        vehicle = Vehicle.connect(self.api_url)
        vehicle.wait_vehicle(30.0)
        return vehicle

    def gcs(self, observer: Vehicle, *args: str, timeout: float = 240.0) -> tuple[int, str]:
        """Run `python -m gcs --url <GCS link> args...`, reading the observer meanwhile; (exit code, output)."""
        out = self.folder / f"gcs-{args[0]}.log"
        with open(out, "w") as f:
            proc = subprocess.Popen([sys.executable, "-m", "gcs", "--url", self.gcs_url, "--timeout", "30", *args],
                                    stdout=f, stderr=subprocess.STDOUT)
            end = time.monotonic() + timeout
            while proc.poll() is None and time.monotonic() < end:
                observer.read(0.02)
            if proc.poll() is None:
                proc.kill()
        return proc.wait(), out.read_text()

    def truth_rows(self) -> list[dict[str, float]]:
        """The simulator's ground-truth log so far, one dict per row (world ENU, SI); [] before it exists."""
        if not self.truth.exists():
            return []
        with open(self.truth) as f:
            return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f) if None not in row.values()]

    def stop(self) -> None:
        """Stop both processes and close the logs."""
        for proc in self.procs:
            if proc.poll() is None:
                proc.terminate()
        for proc in self.procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
        for log in self._logs:
            log.close()


class ModeRecorder:
    """The sequence of distinct modes, and the NAMED_VALUE_FLOAT names, an observer sees on the wire."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.modes: list[str] = []
        self.since: dict[str, float] = {}  #: mode -> vehicle time it was last entered, s
        self.named: set[str] = set()
        self._vehicle = vehicle
        self.armed_seen = False
        vehicle.on_message = self._on_message

    def _on_message(self, msg) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.autopilot != 8:  # 8: MAV_AUTOPILOT_INVALID (GCS, simulator)
            mode = mode_name(msg.custom_mode)
            if not self.modes or self.modes[-1] != mode:
                self.modes.append(mode)
                self.since[mode] = self._vehicle.telemetry.time_boot
            self.armed_seen |= bool(msg.base_mode & 128)
        elif kind == "NAMED_VALUE_FLOAT":
            self.named.add(msg.name)


def rows_between(rows: list[dict[str, float]], t0: float, t1: float) -> list[dict[str, float]]:
    """Truth rows with t0 <= t <= t1."""
    return [r for r in rows if t0 <= r["t"] <= t1]


def swing_deg(row: dict[str, float]) -> float:
    """The larger of |alpha|, |beta| in a truth row, deg."""
    return math.degrees(max(abs(row["alpha"]), abs(row["beta"])))
