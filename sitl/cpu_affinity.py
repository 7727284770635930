"""Pinning a process to one CPU core (`--cpu`): the simulator and the autopilot of a lockstep pair
run fastest on the same core, since they take turns and a wake-up on the same core is cheap."""
from __future__ import annotations

import os


def allowed_cpus() -> list[int]:
    """The cores this process may run on (all of them when the OS cannot say)."""
    try:
        return sorted(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return list(range(os.cpu_count() or 1))


def cpu_for_instance(instance: int) -> int:
    """The core a stack puts instance i's simulator and autopilot on: one per instance, round robin."""
    cpus = allowed_cpus()
    return cpus[instance % len(cpus)]


def pin_to_cpu(cpu: int) -> None:
    """Run this process on core cpu only; SystemExit with the reason if that core can't be used."""
    try:
        os.sched_setaffinity(0, {cpu})
    except AttributeError:
        raise SystemExit("--cpu: this operating system has no CPU affinity (Linux only)") from None
    except (OSError, ValueError) as e:
        raise SystemExit(f"--cpu {cpu}: cannot run on that core ({e}); allowed: {allowed_cpus()}") from None
