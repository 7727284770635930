"""The three real processes on loopback: `python -m sitl`, `python -m autopilot`, `python -m gcs`.

The simulator and the autopilot are qspse.stack's (also behind `qspse up`); they run lockstep
at --speed max unless a test says otherwise."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
import time
from pathlib import Path

from gcs.telemetry import mode_name
from gcs.vehicle import Vehicle
from qspse.stack import Stack as ProcessStack
from qspse.stack import child_env, wait_heartbeat

#: a short mission with the load (local NED about home): take off to 2 m, one waypoint at 2.5 m, land
SHORT_MISSION = """
[[item]]
type = "takeoff"
alt = 2.0

[[item]]
type = "waypoint"
north = 1.5
east = -1.0
alt = 2.5

[[item]]
type = "land"
"""


class Stack(ProcessStack):
    """qspse.stack's simulator + autopilot of one free instance, plus what the tests need: an observer
    on the API link, GCS CLI processes on the GCS link, the truth log, extra processes."""

    def __init__(
        self, folder: Path, sim_args: tuple[str, ...] = (), ap_args: tuple[str, ...] = (), speed: str = "max"
    ) -> None:
        super().__init__(folder, speed=speed, sim_args=sim_args, ap_args=ap_args)
        self.i = self.instance  #: the instance number
        self._extra: list[subprocess.Popen] = []

    def spawn(self, name: str, *argv: str) -> None:
        """Start another `python argv...` with its output in <folder>/<name>.log; stopped by stop()."""
        log = open(self.folder / f"{name}.log", "w")
        self._logs.append(log)
        self._extra.append(
            subprocess.Popen([sys.executable, *argv], stdout=log, stderr=subprocess.STDOUT, env=child_env())
        )

    def stop(self, grace: float = 10.0) -> dict[str, int]:
        """Stop the extra processes, then the simulator and the autopilot."""
        for proc in self._extra:
            if proc.poll() is None:
                proc.terminate()
            proc.wait(timeout=grace)
        return super().stop(grace)

    def log(self, name: str) -> str:
        """What a process (sitl, autopilot, ...) has written so far."""
        return (self.folder / f"{name}.log").read_text()

    def observer(self) -> Vehicle:
        """A GCS library client on the autopilot's API link (the CLI uses the GCS link)."""
        return wait_heartbeat(self.ports.api_url, 120.0, self)

    def gcs(self, observer: Vehicle, *args: str, timeout: float = 600.0) -> tuple[int, str]:
        """Run `python -m gcs --url <GCS link> args...`, reading the observer meanwhile; (exit code, output)."""
        out = self.folder / f"gcs-{args[0]}.log"
        with open(out, "w") as f:
            proc = subprocess.Popen(
                [sys.executable, "-m", "gcs", "--url", self.ports.gcs_url, "--timeout", "30", *args],
                stdout=f,
                stderr=subprocess.STDOUT,
                env=child_env(),
            )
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


class ModeRecorder:
    """What an observer sees on the wire: the sequence of distinct modes, the NAMED_VALUE_FLOAT names,
    the STATUSTEXTs and the mission items reached (in order)."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.modes: list[str] = []
        self.since: dict[str, float] = {}  #: mode -> vehicle time it was last entered, s
        self.named: set[str] = set()
        self.texts: list[str] = []
        self.reached: list[int] = []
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
        elif kind == "STATUSTEXT":
            self.texts.append(msg.text)
        elif kind == "MISSION_ITEM_REACHED" and msg.seq not in self.reached:
            self.reached.append(msg.seq)


def rows_between(rows: list[dict[str, float]], t0: float, t1: float) -> list[dict[str, float]]:
    """Truth rows with t0 <= t <= t1."""
    return [r for r in rows if t0 <= r["t"] <= t1]


def swing_deg(row: dict[str, float]) -> float:
    """The larger of |alpha|, |beta| in a truth row, deg."""
    return math.degrees(max(abs(row["alpha"]), abs(row["beta"])))
