"""Resident memory of the simulator and autopilot processes over a real-time flight: prints figures,
asserts nothing.

Starts `python -m sitl` (lockstep, real time) and `python -m autopilot` on a free instance,
takes off to 2 m with `python -m gcs takeoff 2 --wait`, hovers, and samples each process's
resident set (VmRSS) and peak (VmHWM) from /proc every --sample seconds for --minutes
minutes. Prints each sample as it is taken, then per process: RSS after the first minute,
at the end, the growth in between, and the peak. Linux only (/proc).

Run: python bench/bench_memory.py [--minutes 15] [--sample 10]
"""

from __future__ import annotations

import argparse
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _free(port: int) -> bool:
    """True when a UDP port on loopback can be bound."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
            return True
        except OSError:
            return False


def free_instance() -> int:
    """An instance number (200..259) whose simulator, GCS and API ports are free."""
    for i in range(200, 260):
        if all(_free(p) for p in (4560 + i, 18570 + i, 14580 + i, 14540 + i)):
            return i
    raise RuntimeError("no free instance in 200..259")


def memory_kib(pid: int) -> tuple[int, int]:
    """(VmRSS, VmHWM) of a process, KiB."""
    fields = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            fields[key] = int(value.split()[0])
    return fields["VmRSS"], fields["VmHWM"]


def main() -> None:
    """Fly, sample, print."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=15.0, help="flight length, real-time minutes (default 15)")
    ap.add_argument("--sample", type=float, default=10.0, help="sampling period, s (default 10)")
    args = ap.parse_args()
    i = free_instance()
    logs = Path(tempfile.mkdtemp(prefix="bench_memory_"))
    procs = {}
    for name, argv in (
        ("sitl", ["-m", "sitl", "--instance", str(i)]),
        ("autopilot", ["-m", "autopilot", "--instance", str(i)]),
    ):
        procs[name] = subprocess.Popen(
            [sys.executable, *argv], stdout=open(logs / f"{name}.log", "w"), stderr=subprocess.STDOUT
        )
    print(f"instance {i}; logs in {logs}", flush=True)
    try:
        takeoff = subprocess.run(
            [
                sys.executable,
                "-m",
                "gcs",
                "--url",
                f"udpout:127.0.0.1:{18570 + i}",
                "--timeout",
                "30",
                "takeoff",
                "2",
                "--wait",
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
        print(
            f"takeoff exit {takeoff.returncode}: {takeoff.stdout.strip().splitlines()[-1:] or takeoff.stderr[-200:]}",
            flush=True,
        )
        t0 = time.monotonic()
        samples: dict[str, list[tuple[float, int, int]]] = {n: [] for n in procs}
        print(f"{'t (s)':>7} " + " ".join(f"{n + ' RSS/peak (MiB)':>26}" for n in procs), flush=True)
        while True:
            t = time.monotonic() - t0
            row = []
            for name, proc in procs.items():
                if proc.poll() is not None:
                    raise RuntimeError(f"{name} exited with {proc.returncode}; see {logs / (name + '.log')}")
                rss, hwm = memory_kib(proc.pid)
                samples[name].append((t, rss, hwm))
                row.append(f"{rss / 1024:12.1f} / {hwm / 1024:11.1f}")
            print(f"{t:7.0f} " + " ".join(row), flush=True)
            if t >= args.minutes * 60.0:
                break
            time.sleep(args.sample)
        status = subprocess.run(
            [sys.executable, "-m", "gcs", "--url", f"udpout:127.0.0.1:{18570 + i}", "--timeout", "30", "status"],
            capture_output=True,
            text=True,
            timeout=60,
        )
        print("vehicle at the end:", " | ".join(status.stdout.strip().splitlines()[:4]))
        print(f"\n{'process':10} {'RSS at 1 min':>13} {'RSS at end':>11} {'growth':>9} {'peak':>9}  (MiB)")
        for name, rows in samples.items():
            after = [r for r in rows if r[0] >= 60.0] or rows
            first, last = after[0][1] / 1024, rows[-1][1] / 1024
            print(f"{name:10} {first:13.1f} {last:11.1f} {last - first:+9.2f} {rows[-1][2] / 1024:9.1f}")
    finally:
        for proc in procs.values():
            proc.terminate()
        for proc in procs.values():
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()


if __name__ == "__main__":
    main()
