"""How the simulator and the autopilot use CPU cores: pinning to one core (`--cpu`) and spinning
for the next datagram before blocking (`--spin-us`).

A lockstep pair takes turns, so on one core a wake-up is cheap; across cores (on a VM) it costs
more than a frame, unless the waiting side polls instead of sleeping. `SpinWait` is the pure
rule for when to poll; the processes own the sockets and the clock.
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


class SpinWait:
    """Whether to poll for the next datagram before blocking: only while datagrams keep arriving
    within the window (lockstep at full speed), so a real-time run never burns a core."""

    def __init__(self, window_s: float) -> None:
        """window_s: how long to poll before blocking, s (0: never poll)."""
        self.window_s = window_s
        self._last_wait_s = 0.0

    def deadline(self, now: float) -> float | None:
        """Until when (s, the caller's clock) to poll before blocking; None: block at once."""
        if self.window_s <= 0.0 or self._last_wait_s > self.window_s:
            return None
        return now + self.window_s

    def waited(self, seconds: float) -> None:
        """How long the last wait for a datagram took, s."""
        self._last_wait_s = seconds
