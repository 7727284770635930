"""Instructions per lockstep frame (both sides, one process), counted by valgrind's callgrind: load-independent.

The real SimCore (case 1) and the real Autopilot (armed, then an offboard step to (2, 2, 2) ENU) hand frames
over in memory, as in bench_lockstep.py's per-piece costs; the run is counted twice (--short and --long frames
after the same start) and the difference divided by the frames between them, so start-up and imports cancel.
A tree run compiled (mypyc, `python setup.py build_ext --inplace` in it) counts what users run; QSPSE_PURE=1
counts the source.

With --processes it counts the real `python -m sitl` and `python -m autopilot` instead (both under callgrind,
case 1 hold, zenoh off, --seconds-short and --seconds-long of simulated time at --rate, difference divided by the
frames between): what each process spends a frame with its sockets, its loop and its garbage collector (wall-clock
work such as the autopilot's 50 Hz tick counts more per frame than at full speed: valgrind runs ~50x slower).

Run: python bench/frame_instructions.py [--reference TREE] [--short 500] [--long 2500]
     python bench/frame_instructions.py --processes [--rate 1000] [--reference TREE]
(prints this tree's figure, and the reference tree's beside it; each count takes about a minute)
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile

_COLLECTED = re.compile(r"Collected : ([\d,]+)")


def _child(frames: int) -> None:
    """Run `frames` frames after the 400-frame start (what callgrind counts)."""
    import logging
    import time

    logging.getLogger("sitl").setLevel(logging.ERROR)
    logging.getLogger("autopilot").setLevel(logging.ERROR)
    from autopilot.app import COMPONENT, Autopilot, AutopilotConfig
    from autopilot.commander import Setpoint
    from common.link.channel import MavChannel
    from common.link.sim_link import SIM_LINK_MESSAGES
    from common.link.tlog import TlogWriter
    from common.modes import Mode
    from sitl.core import SimCore
    from sitl.options import SimOptions

    class Memory:
        def __init__(self) -> None:
            self.sent: list[bytes] = []

        def send(self, data: bytes) -> None:
            self.sent.append(data)

    core = SimCore(SimOptions(scenario="case1"))
    tlog = TlogWriter(open(os.devnull, "wb"), flush_each=False)
    sim = MavChannel("sim", Memory(), 1, COMPONENT, tlog, robust=False, fast=SIM_LINK_MESSAGES)  # type: ignore[arg-type]
    links = [MavChannel(n, Memory(), 1, COMPONENT, tlog) for n in ("gcs", "api")]  # type: ignore[arg-type]
    ap = Autopilot(AutopilotConfig(start_armed=True), sim, links)
    target = Setpoint(pos=(2.0, 2.0, 2.0))

    def step() -> None:
        frame = core.frame()
        ap.on_sim_datagram(frame, time.monotonic())
        answer = sim.transport.sent[-1]  # type: ignore[attr-defined]
        for ch in (sim, *links):
            ch.transport.sent.clear()  # type: ignore[attr-defined]
        core.receive(answer)
        core.advance()

    for _ in range(200):
        step()
    ap.commander.offboard_setpoint(target, time.monotonic())
    ap.commander.set_mode(Mode.OFFBOARD, time.monotonic())
    for i in range(200 + frames):
        if i % 20 == 0:
            ap.commander.offboard_setpoint(target, time.monotonic())
        step()


def count(tree: str, frames: int) -> int:
    """Instructions callgrind counts for the whole child run of `frames` frames from tree."""
    return callgrind_count(os.path.abspath(__file__), tree, "--child", str(frames))


def callgrind_count(script: str, tree: str, *args: str) -> int:
    """Instructions callgrind counts for the whole run of `python script args...` from tree (PYTHONPATH)."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg.out", sys.executable]
        argv += [script, *args]
        # one BLAS thread: callgrind counts every thread, and OpenBLAS's idle workers spin a varying while
        env = {**os.environ, "PYTHONPATH": tree, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
        out = subprocess.run(argv, cwd=tree, env=env, capture_output=True, text=True, check=True).stderr
    match = _COLLECTED.search(out)
    if match is None:
        raise RuntimeError("callgrind gave no count: " + out[-500:])
    return int(match.group(1).replace(",", ""))


def count_processes(tree: str, seconds: float, rate: int, instance: int) -> tuple[int, int]:
    """Instructions callgrind counts for the whole simulator and autopilot processes of a run of `seconds`
    simulated seconds at `rate` Hz (physics at 1 kHz) from tree: (simulator, autopilot)."""
    env = {**os.environ, "PYTHONPATH": tree, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as tmp:

        def valgrind(name: str) -> list[str]:
            return ["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/{name}.out", sys.executable]

        sim_argv = valgrind("sim") + ["-m", "sitl", "--instance", str(instance), "--speed", "max", "--scenario"]
        sim_argv += ["case1", "--duration", str(seconds), "--zenoh", "off", "--rate", str(rate)]
        sim_argv += ["--substeps", str(max(1, 1000 // rate))]
        ap_argv = valgrind("ap") + ["-m", "autopilot", "--instance", str(instance), "--armed", "--zenoh", "off"]
        ap_argv += ["--tlog", f"{tmp}/a.tlog", "--param-file", f"{tmp}/p.json", "--mission-file", f"{tmp}/m.json"]
        sim = subprocess.Popen(sim_argv, cwd=tree, env=env, stderr=subprocess.PIPE, text=True)
        ap = subprocess.Popen(ap_argv, cwd=tree, env=env, stderr=subprocess.PIPE, text=True)
        sim_err = sim.communicate(timeout=1800)[1]
        ap.send_signal(signal.SIGINT)
        ap_err = ap.communicate(timeout=300)[1]
    counts = []
    for err in (sim_err, ap_err):
        found = _COLLECTED.findall(err)
        if not found:
            raise RuntimeError("callgrind gave no count: " + err[-500:])
        counts.append(int(found[-1].replace(",", "")))
    return counts[0], counts[1]


def per_frame_processes(tree: str, short_s: float, long_s: float, rate: int, instance: int) -> tuple[float, float]:
    """Instructions per frame of tree's simulator and autopilot processes (see `count_processes`)."""
    a, b = count_processes(tree, short_s, rate, instance), count_processes(tree, long_s, rate, instance)
    frames = (long_s - short_s) * rate
    return (b[0] - a[0]) / frames, (b[1] - a[1]) / frames


def per_frame(tree: str, short: int, long: int) -> float:
    """Instructions per frame of tree: (count(long) - count(short)) / (long - short)."""
    return (count(tree, long) - count(tree, short)) / (long - short)


def main() -> None:
    """Print the instructions per frame of this tree and, if given, of a reference tree."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--reference", metavar="TREE", help="another source tree counted the same way")
    ap.add_argument("--short", type=int, default=500, help="frames of the shorter run (default 500)")
    ap.add_argument("--long", type=int, default=2500, help="frames of the longer run (default 2500)")
    ap.add_argument("--processes", action="store_true", help="count the real simulator and autopilot processes")
    ap.add_argument("--rate", type=int, default=1000, help="--processes: lockstep rate, Hz (default 1000)")
    # 2 s and 6 s: a 1 s run still holds one-off costs (frame shapes first sent, the first collections) that the
    # 3 s one holds differently (1 s / 3 s read 14 k a simulator frame where 2 s / 6 s read 39 k twice)
    ap.add_argument("--seconds-short", type=float, default=2.0, help="--processes: shorter run, simulated s")
    ap.add_argument("--seconds-long", type=float, default=6.0, help="--processes: longer run, simulated s")
    ap.add_argument("--instance", type=int, default=197, help="--processes: simulator instance (default 197)")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        _child(args.child)
        return
    if shutil.which("valgrind") is None:
        print("valgrind not found (apt-get install valgrind)")
        return
    here = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
    trees = [("this tree", here)] + ([("reference", os.path.abspath(args.reference))] if args.reference else [])
    for name, tree in trees:
        pure = os.environ.get("QSPSE_PURE") == "1"
        print(f"{name:10} ({tree}{', QSPSE_PURE=1' if pure else ''}): ", end="", flush=True)
        if args.processes:
            sim, ap_ = per_frame_processes(tree, args.seconds_short, args.seconds_long, args.rate, args.instance)
            print(f"{args.rate} Hz: simulator {sim / 1000:.1f} k + autopilot {ap_ / 1000:.1f} k instructions per frame")
            continue
        print(f"{per_frame(tree, args.short, args.long) / 1000:.1f} k instructions per frame (simulator + autopilot)")


if __name__ == "__main__":
    main()
