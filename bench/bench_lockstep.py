"""Lockstep speed-up over real time at a 1 kHz control rate, and where the time goes (prints figures).

Measured in one run:
  1. the raw loopback UDP round trip between two processes (one small datagram each way),
     placed by the scheduler, on two cores, and on one core;
  2. the wall time per frame of each piece on the path, in one process: the real SimCore
     (case 1 start) and the real Autopilot (armed, then an offboard step to (2, 2, 2) ENU)
     handing frames over in memory: decode, physics, encode, and the autopilot's decode,
     measurement, control law (timed apart on the last 1000 frames) and the rest;
  3. `python -m sitl --speed max --scenario case1` against a minimal answering peer (the
     simulator alone, through the same FastCodec) and against the real `python -m autopilot`
     flying the case 1 step (offboard set point (2, 2, 2) ENU from a ground station in this
     process that only sends, so that this process leaves its core idle: on this VM a busy
     second core slows the first), once placed by the scheduler and once with both on one
     core (`--cpu 0`); for each, the user and system CPU per frame of both processes (from
     /proc) and where the vehicle ended (truth log).

Run: python bench/bench_lockstep.py [--seconds S] [--instance I]
"""

from __future__ import annotations

import argparse
import csv
import logging
import multiprocessing
import os
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time

from pymavlink.dialects.v20 import common as mavlink

from common.modes import Mode
from gcs.vehicle import SETPOINT_MASK
from qspse.stack import Ports
from sitl.core import SimCore
from sitl.options import SimOptions

SUMMARY = re.compile(r"([\d.]+)x real time")


def _echo(port: int, cpu: int | None) -> None:
    """Child process: send every datagram back until told 'q' (on cpu if given)."""
    if cpu is not None:
        os.sched_setaffinity(0, {cpu})
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", port))
    while True:
        data, addr = s.recvfrom(2048)
        if data == b"q":
            return
        s.sendto(data, addr)


def udp_round_trip_us(port: int, cpus: tuple[int, int] | None, n: int = 20000) -> float:
    """Mean wall time of one 60-byte datagram to another process and back, us (cpus: this one's, the echo's)."""
    child = multiprocessing.Process(target=_echo, args=(port, cpus[1] if cpus else None), daemon=True)
    child.start()
    before = os.sched_getaffinity(0)
    if cpus is not None:
        os.sched_setaffinity(0, {cpus[0]})
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.settimeout(2.0)
    msg, addr = b"x" * 60, ("127.0.0.1", port)
    for _ in range(100):  # until the child is up
        s.sendto(msg, addr)
        try:
            s.recvfrom(2048)
            break
        except TimeoutError:
            pass
    t0 = time.perf_counter()
    for _ in range(n):
        s.sendto(msg, addr)
        s.recvfrom(2048)
    dt = time.perf_counter() - t0
    s.sendto(b"q", addr)
    child.join(2.0)
    os.sched_setaffinity(0, before)
    return dt / n * 1e6


def _per_call_us(fn, n: int) -> float:
    """Mean wall time of fn() over n calls, us."""
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n * 1e6


class _Memory:
    """An in-memory transport: what is sent is kept for the benchmark to hand on."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def send(self, data: bytes) -> None:
        self.sent.append(data)

    def recv(self, limit: int = 0) -> list:
        return []

    def fileno(self) -> int:
        return -1

    def close(self) -> None:
        pass


def _in_memory_pair() -> tuple:
    """The real SimCore (case 1) and Autopilot (armed) with their links in memory: (core, ap, sim link, links)."""
    from autopilot.app import COMPONENT, Autopilot, AutopilotConfig
    from common.link.channel import MavChannel
    from common.link.sim_link import SIM_LINK_MESSAGES
    from common.link.tlog import TlogWriter

    core = SimCore(SimOptions(scenario="case1"))
    tlog = TlogWriter(open(os.devnull, "wb"), flush_each=False)
    sim = MavChannel("sim", _Memory(), 1, COMPONENT, tlog, robust=False, fast=SIM_LINK_MESSAGES)
    links = [MavChannel(n, _Memory(), 1, COMPONENT, tlog) for n in ("gcs", "api")]
    return core, Autopilot(AutopilotConfig(start_armed=True), sim, links), sim, links


def warm_and_cold_frame_cpu_us(frames: int = 2000) -> tuple[float, float]:
    """CPU time (this thread's, us) of one in-memory lockstep frame of both sides (`_in_memory_pair`, holding
    case 1's start), back to back and each after sleeping to the next millisecond as a real-time run does: the
    host's cost of starting a frame cold, apart from any code (the same frames, the same work)."""
    core, ap, sim, links = _in_memory_pair()
    cpu = time.thread_time

    def step() -> None:
        ap.on_sim_datagram(core.frame(), time.monotonic())
        answer = sim.transport.sent[-1]
        for ch in (sim, *links):
            ch.transport.sent.clear()
        core.receive(answer)
        core.advance()

    for _ in range(400):
        step()
    t0 = cpu()
    for _ in range(frames):
        step()
    warm = (cpu() - t0) / frames
    cold, deadline = 0.0, time.monotonic()
    for _ in range(frames):
        deadline += 0.001
        time.sleep(max(0.0, deadline - time.monotonic()))
        t0 = cpu()
        step()
        cold += cpu() - t0
    return 1e6 * warm, 1e6 * cold / frames


def piece_costs_us(frames: int = 6000) -> dict[str, float]:
    """Per-frame wall time of each piece of the lockstep path, us: the real SimCore (case 1 start) and the
    real Autopilot (armed, then an offboard step to (2, 2, 2) ENU) in this process, frames handed over in
    memory. The simulator's pieces and the autopilot's whole frame are timed as they run; the autopilot's
    decode, measurement and control law again apart on the last 1000 frames (compiled objects cannot be
    wrapped), the rest of its frame is the difference."""
    from autopilot.commander import Setpoint as Sp
    from autopilot.control import make_controller
    from autopilot.param_binding import controller_gains, controller_name
    from common.link.sim_link import FrameAssembler
    from common.modes import Mode

    core, ap, sim, links = _in_memory_pair()
    keys = (
        "sim: decode HIL_ACTUATOR_CONTROLS + motor input",
        "sim: physics step (rigid, rotors)",
        "sim: encode frame (4 messages, 6 every 20 ms)",
        "autopilot: decode frame",
        "autopilot: measurement from the messages",
        "autopilot: control law (the one flying, QSP_CTRL)",
        "autopilot: commander, encode, telemetry, log",
    )
    totals = dict.fromkeys(keys, 0.0)
    clock, wall_ap, recent, refs = time.perf_counter, 0.0, [], []

    def step() -> None:
        nonlocal wall_ap
        t0 = clock()
        frame = core.frame()
        t1 = clock()
        ap.on_sim_datagram(frame, time.monotonic())
        t2 = clock()
        recent.append(frame)
        refs.append(ap.ref)
        answer = sim.transport.sent[-1]
        sim.transport.sent.clear()
        for ch in links:
            ch.transport.sent.clear()
        core.receive(answer)
        t3 = clock()
        core.advance()
        t4 = clock()
        totals[keys[2]] += t1 - t0
        totals[keys[0]] += t3 - t2
        totals[keys[1]] += t4 - t3
        wall_ap += t2 - t1

    for _ in range(200):
        step()
    ap.commander.offboard_setpoint(Sp(pos=(2.0, 2.0, 2.0)), time.monotonic())
    ap.commander.set_mode(Mode.OFFBOARD, time.monotonic())
    for _ in range(200):
        ap.commander.offboard_setpoint(Sp(pos=(2.0, 2.0, 2.0)), time.monotonic())
        step()
    for k in totals:
        totals[k] = 0.0
    wall_ap = 0.0
    recent.clear()
    refs.clear()
    for i in range(frames):
        if i % 20 == 0:
            ap.commander.offboard_setpoint(Sp(pos=(2.0, 2.0, 2.0)), time.monotonic())
        step()
    # apart, on the last 1000 frames: parse, assemble, and a fresh law of the one flying (its parameters), flying
    # them to the references the autopilot gave its own law
    last, last_refs, scale = recent[-1000:], refs[-1000:], frames / 1000
    t0 = clock()
    parsed = [sim.parse(f) for f in last]
    t1 = clock()
    assembler = FrameAssembler()
    measurements = [m for msgs in parsed for m in assembler.measurements(msgs)]
    t2 = clock()
    name = controller_name(ap.params)
    law = make_controller(name, ap.cfg.model, controller_gains(ap.params, name))
    for meas, ref in zip(measurements, last_refs):
        if ref is not None:
            law.update(meas, ref, 0.001)
    t3 = clock()
    totals[keys[3]], totals[keys[4]], totals[keys[5]] = (t1 - t0) * scale, (t2 - t1) * scale, (t3 - t2) * scale
    totals[keys[6]] = wall_ap - totals[keys[3]] - totals[keys[4]] - totals[keys[5]]
    return {k: v / frames * 1e6 for k, v in totals.items()}


def _cpu_s(pid: int) -> tuple[float, float]:
    """User and system CPU seconds a process has used so far (Linux /proc)."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    tick = os.sysconf("SC_CLK_TCK")
    return int(fields[11]) / tick, int(fields[12]) / tick


class _TalkingGcs(threading.Thread):
    """A ground station that only talks, so that this process leaves its core idle: every 20 ms (wall) a
    HEARTBEAT and the case 1 set point (2, 2, 2) ENU, and OFFBOARD every 0.5 s, to the API link."""

    def __init__(self, instance: int) -> None:
        super().__init__(daemon=True)
        self.stop = threading.Event()
        self._mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._addr, self._target = ("127.0.0.1", Ports(instance).api), instance + 1

    def run(self) -> None:
        mav, t_mode = self._mav, -1.0
        while not self.stop.wait(0.02):
            msgs = [
                mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3),
                mavlink.MAVLink_set_position_target_local_ned_message(
                    0,
                    self._target,
                    1,
                    mavlink.MAV_FRAME_LOCAL_NED,
                    SETPOINT_MASK,
                    2.0,
                    2.0,
                    -2.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                ),
            ]
            if time.monotonic() - t_mode >= 0.5:  # OFFBOARD every 0.5 s: whenever the autopilot is up
                t_mode = time.monotonic()
                msgs.append(
                    mavlink.MAVLink_command_long_message(
                        self._target,
                        1,
                        mavlink.MAV_CMD_DO_SET_MODE,
                        0,
                        mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                        *Mode.OFFBOARD.value,
                        0.0,
                        0.0,
                        0.0,
                        0.0,
                    )
                )
            try:
                self._sock.sendto(b"".join(m.pack(mav) for m in msgs), self._addr)
            except OSError:  # the autopilot not up yet
                pass
        self._sock.close()


#: where the two processes run: (simulator's core, autopilot's core) or None (the scheduler's choice), and whether
#: they poll for each other's datagrams before blocking (only where each has a core of its own)
PLACEMENTS = {
    "one core": ((0, 0), False),
    "two cores": ((0, 1), True),
    "scheduler": (None, False),
}
SPIN_US = 500  #: --spin of both processes where the placement polls


def _knows_spin(tree: str) -> bool:
    """Whether both processes of the source tree take --spin (so a reference is placed as this tree is)."""
    try:
        sources = [open(os.path.join(tree, pkg, "__main__.py")).read() for pkg in ("sitl", "autopilot")]
        sources.append(open(os.path.join(tree, "sitl", "options.py")).read())
    except OSError:
        return False
    return '"--spin"' in sources[1] and any('"--spin"' in src for src in (sources[0], sources[2]))


def lockstep_run(
    tree: str, instance: int, seconds: float, placement: str, speed: str = "max", rate: int = 1000, substeps: int = 1
) -> dict:
    """One `python -m sitl --scenario case1` run (from the source tree `tree`) against the real autopilot flying the
    case 1 step (set point (2, 2, 2) ENU by offboard, from `_TalkingGcs`), placed as `PLACEMENTS[placement]`.
    Returns the speed-up, the CPU each process used per frame (user, sys, us, sampled from 0.5 s after the first
    frame to the end) and where the vehicle ended (world ENU, m)."""
    cpus, spin = PLACEMENTS[placement]
    spin_args = ("--spin", str(SPIN_US)) if spin and _knows_spin(tree) else ()  # an older reference may not
    sim_pin = ("--cpu", str(cpus[0])) if cpus else ()
    ap_pin = ("--cpu", str(cpus[1])) if cpus else ()
    env = {**os.environ, "PYTHONPATH": tree}
    with tempfile.TemporaryDirectory() as tmp:
        truth = f"{tmp}/truth.csv"
        sim_argv = [sys.executable, "-m", "sitl", "--instance", str(instance), "--speed", speed]
        sim_argv += ["--scenario", "case1", "--duration", str(seconds), "--rate", str(rate), "--substeps"]
        sim_argv += [str(substeps), "--truth-log", truth, "--truth-rate", "10", *sim_pin, *spin_args]
        sim = subprocess.Popen(
            sim_argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env, cwd=tree
        )
        ap_argv = [sys.executable, "-m", "autopilot", "--instance", str(instance), "--armed", "--tlog"]
        ap_argv += [f"{tmp}/a.tlog", "--param-file", f"{tmp}/p.json", *ap_pin, *spin_args]
        other = subprocess.Popen(
            ap_argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env, cwd=tree
        )
        gcs = _TalkingGcs(instance)
        gcs.start()
        try:
            started = time.monotonic() + 60.0
            while time.monotonic() < started and sim.poll() is None and other.poll() is None:
                if os.path.exists(truth) and os.path.getsize(truth) > 300:  # a header and a first row: flying
                    break
                time.sleep(0.02)
            time.sleep(0.5)
            if other.poll() is not None:
                return {"speed": None, "why": "autopilot exited: " + other.stderr.read().strip()[-300:]}
            first = last = (_cpu_s(sim.pid), _cpu_s(other.pid), time.monotonic())
            deadline = time.monotonic() + seconds * 20 + 60
            while sim.poll() is None and time.monotonic() < deadline:
                try:
                    last = (_cpu_s(sim.pid), _cpu_s(other.pid), time.monotonic())
                except (FileNotFoundError, ProcessLookupError):
                    break
                time.sleep(0.02)
            if sim.poll() is None:
                sim.terminate()
            err = sim.communicate()[1]
        finally:
            for proc in (sim, other):
                if proc.poll() is None:
                    proc.terminate()
                    proc.wait()
            gcs.stop.set()
        with open(truth) as f:
            rows = list(csv.DictReader(f))
    match = SUMMARY.search(err)
    if not match:
        return {"speed": None, "why": err.strip().splitlines()[-1] if err.strip() else "no summary"}
    factor = float(match.group(1))
    frames = (last[2] - first[2]) * factor * rate  # frames run while the CPU was sampled

    def per(a: float, b: float) -> float:
        return 1e6 * (b - a) / frames if frames > 0 else float("nan")

    sim_cpu = (per(first[0][0], last[0][0]), per(first[0][1], last[0][1]))
    ap_cpu = (per(first[1][0], last[1][0]), per(first[1][1], last[1][1]))
    return {
        "speed": factor,
        "wall_us": 1e6 * (last[2] - first[2]) / frames if frames > 0 else float("nan"),
        "sim": sim_cpu,
        "ap": ap_cpu,
        "cpu": sum(sim_cpu) + sum(ap_cpu),
        "end": tuple(float(rows[-1][k]) for k in "xyz") if rows else None,
    }


def _line(r: dict) -> str:
    if r["speed"] is None:
        return f"not measured ({r['why']})"
    end = "" if r["end"] is None else " ended at ({:.2f}, {:.2f}, {:.2f})".format(*r["end"])
    return (
        f"{r['speed']:6.2f}x real time, CPU {r['cpu']:6.1f} us a frame (sim {r['sim'][0]:5.1f} + {r['sim'][1]:4.1f}, "
        f"autopilot {r['ap'][0]:5.1f} + {r['ap'][1]:4.1f}){end}"
    )


def main() -> None:
    """Print the round trips, the per-piece costs and, per placement, the speed-ups and CPU per frame."""
    logging.getLogger("sitl").setLevel(logging.ERROR)  # the in-process core's motor warnings
    logging.getLogger("autopilot").setLevel(logging.ERROR)
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per --speed max run (default 30)")
    ap.add_argument("--real-time", type=float, default=5.0, help="simulated seconds per --speed 1 run (default 5)")
    ap.add_argument("--instance", type=int, default=199, help="simulator instance to use (default 199)")
    ap.add_argument(
        "--reference",
        default=None,
        metavar="TREE",
        help="another source tree (e.g. a worktree of main) whose processes are measured the same way, alternating",
    )
    ap.add_argument("--placements", default=",".join(PLACEMENTS), help="comma-separated placements to run")
    ap.add_argument("--skip-pieces", action="store_true", help="skip the in-process per-piece costs")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, python {sys.version.split()[0]}, load {os.getloadavg()[0]:.2f}")
    from qspse.placement import fastest, probe

    rates = probe()
    print(
        "qspse up --speed max would place the pair: "
        + fastest(rates)
        + " (probe turns/s: "
        + ", ".join(f"{k} {v:.0f}" for k, v in rates.items())
        + ")"
    )
    port = 14900 + args.instance % 100
    rtts = {}
    for cpus, where in ((None, "any cores"), ((0, 1), "cores 0 and 1"), ((0, 0), "both on core 0")):
        rtts[where] = udp_round_trip_us(port, cpus)
        print(f"raw loopback UDP round trip (2 processes, 60 B each way), {where:15}: {rtts[where]:7.1f} us")
    warm, cold = warm_and_cold_frame_cpu_us()
    print(
        f"one in-memory frame of both sides, CPU: back to back {warm:6.1f} us, each after an idle ms {cold:6.1f} us "
        f"({cold / warm:.1f}x: what real time costs on this host before any socket)"
    )
    if not args.skip_pieces:
        print("per frame, in one process (real SimCore and Autopilot, case 1 step, frames handed over in memory):")
        costs = piece_costs_us()
        for name, us in costs.items():
            print(f"  {name:52} {us:7.1f} us")
        total = sum(costs.values())
        print(f"  {'sum':52} {total:7.1f} us  -> {1000.0 / total:5.1f}x real time without the link")
    here = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
    trees = [("this tree", here)] + ([("reference", os.path.abspath(args.reference))] if args.reference else [])
    runs = (  # issue 15's goals beside each title; the 250 Hz run flies as many frames as the 1 kHz one
        (
            "1 kHz lockstep, --speed max (goal: >= 15x where qspse up places it, >= 10x anywhere)",
            dict(speed="max", seconds=args.seconds),
        ),
        (
            "1 kHz lockstep, --speed 1 (goal: <= 80 us CPU a frame, both processes)",
            dict(speed="1", seconds=args.real_time),
        ),
        (
            "250 Hz lockstep, 1 kHz physics (--rate 250 --substeps 4), --speed max (goal: >= 40x)",
            dict(speed="max", rate=250, substeps=4, seconds=4 * args.seconds),
        ),
    )
    print(f"case 1 step, python -m sitl + python -m autopilot; placements {PLACEMENTS} (spin: --spin {SPIN_US})")
    for title, kw in runs:
        print(title + ":")
        for placement in args.placements.split(","):
            for name, tree in trees:
                r = lockstep_run(tree, args.instance, placement=placement, **kw)  # type: ignore[arg-type]
                print(f"  {placement:10} {name:10}: {_line(r)}  [load {os.getloadavg()[0]:.2f}]", flush=True)


if __name__ == "__main__":
    main()
