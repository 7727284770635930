"""Missions flown back to back against one simulator + autopilot pair, and what that costs them.

One function serves the suite's short soak and `bench/soak_missions.py`'s long one: each round
runs `python -m gcs mission run FILE --wait` on the same two processes (no mode switch by hand
in between) and records, after the round, the resident memory (MiB) and the open file
descriptors of both processes, read from /proc."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from tests.integration.stack import SHORT_MISSION, Stack


@dataclass
class SoakRecord:
    """Per round: whether it flew, and the processes' resident MiB and open descriptors after it."""

    flown: list[bool] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)
    rss_mib: dict[str, list[float]] = field(default_factory=lambda: {"sitl": [], "autopilot": []})
    fds: dict[str, list[int]] = field(default_factory=lambda: {"sitl": [], "autopilot": []})


def resident_mib(pid: int) -> float:
    """VmRSS of a process, MiB."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return math.nan


def open_fds(pid: int) -> int:
    """How many file descriptors a process holds open."""
    return len(os.listdir(f"/proc/{pid}/fd"))


def fly_missions(stack: Stack, folder: Path, rounds: int, wait_timeout: float = 300.0) -> SoakRecord:
    """Upload and fly SHORT_MISSION `rounds` times in a row on one stack; the record of every round."""
    plan = folder / "soak.toml"
    plan.write_text(SHORT_MISSION)
    obs = stack.observer()
    record = SoakRecord()
    for _ in range(rounds):
        code, out = stack.gcs(
            obs,
            "mission",
            "run",
            str(plan),
            "--wait",
            "--wait-timeout",
            str(wait_timeout),
            timeout=wait_timeout + 120.0,
        )
        stack.check()
        record.flown.append(code == 0 and "mission: done" in out)
        record.outputs.append(out)
        for name, proc in stack.procs.items():
            record.rss_mib[name].append(resident_mib(proc.pid))
            record.fds[name].append(open_fds(proc.pid))
    return record
