"""Pinning a process to one CPU core (`--cpu`).

A lockstep pair takes turns, so on one core a wake-up is cheap, while across cores (on this
VM) it costs more than a frame. Polling instead of sleeping, each process on its own core,
was measured slower still (4.5-4.9x real time against 9-9.8x on one core): the VM's two
cores share one physical core's resources, so a polling process halves the other's speed.
"""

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
