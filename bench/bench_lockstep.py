"""Lockstep speed-up over real time at a 1 kHz control rate, and where the time goes (prints figures).

Measured in one run:
  1. the raw loopback UDP round trip between two processes (one small datagram each way);
  2. in-process costs per control period of the pieces on the path (simulator side and a
     stand-in for the autopilot side: pymavlink parse, controller update, pack);
  3. `python -m sitl --speed max` against a minimal answering peer (the simulator alone);
  4. `python -m sitl --speed max` against the real `python -m autopilot` (the whole loop);
  3 and 4 once placed by the scheduler and once with both processes pinned to one core (on
  this VM a wake-up across cores costs far more than one on the same core).

Run: python bench/bench_lockstep.py [--seconds S] [--instance I]
"""
from __future__ import annotations

import argparse
import logging
import multiprocessing
import os
import re
import socket
import subprocess
import sys
import time

from pymavlink.dialects.v20 import common as mavlink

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


def piece_costs_us(n: int = 3000) -> dict[str, float]:
    """Per-period costs of each piece on the lockstep path, hovering with the load, us."""
    core = SimCore(SimOptions(scenario="hover"))
    p = core.plant.params
    level = p.hover_speed / p.w_max
    ap_mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    hil = mavlink.MAVLink_hil_actuator_controls_message(0, [level] * 4 + [0.0] * 12, 128, 0)
    datagram = hil.pack(ap_mav)
    core.receive(datagram)
    core.frame()  # the first frame carries the heartbeat and the cable truth; measure a typical one
    core.advance()
    frame = core.frame()
    parser = mavlink.MAVLink(None)
    costs = {
        "sim: parse HIL_ACTUATOR_CONTROLS": _per_call_us(lambda: core.receive(datagram), n),
        "sim: physics step (rigid, semi-implicit)": _per_call_us(core.advance, n),
        "sim: encode frame (4 messages, 6 every 20 ms)": _per_call_us(core.frame, n),
        "autopilot: parse frame (4 messages, pymavlink)": _per_call_us(lambda: parser.parse_buffer(frame), n),
        "autopilot: pack HIL_ACTUATOR_CONTROLS": _per_call_us(lambda: hil.pack(ap_mav), n),
    }
    try:
        from autopilot.control import Measurement, Reference, make_controller

        ctrl = make_controller("nftsmc", p)
        meas = Measurement(0.0, (0.0, 0.0, 2.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.01, 0.0))
        ref = Reference((0.0, 0.0, 2.0))
        costs["autopilot: controller update (nftsmc)"] = _per_call_us(lambda: ctrl.update(meas, ref, 0.001), n)
    except Exception as exc:  # the controller is another package's; report and go on
        print(f"(controller not measured: {exc})")
    return costs


def _peer(port: int, cpu: int | None = None) -> None:
    """Child process: a minimal autopilot stand-in answering every frame with hover commands (on cpu if given)."""
    if cpu is not None:
        os.sched_setaffinity(0, {cpu})
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = mavlink.MAVLink_hil_actuator_controls_message(0, [0.62] * 4 + [0.0] * 12, 128, 0)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    addr = ("127.0.0.1", port)
    s.settimeout(0.2)
    while True:
        s.sendto(mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(mav), addr)
        try:
            data, _ = s.recvfrom(4096)
            break
        except TimeoutError:
            pass
    s.settimeout(5.0)
    parser = mavlink.MAVLink(None)
    try:
        while True:
            parsed = parser.parse_buffer(data)
            msg.time_usec = parsed[-1].time_boot_ms * 1000
            s.sendto(msg.pack(mav), addr)
            data, _ = s.recvfrom(4096)
    except (TimeoutError, ConnectionRefusedError):
        return


def sitl_speedup(instance: int, seconds: float, autopilot: bool, cpu: int | None) -> tuple[float | None, str]:
    """Speed-up over real time the simulator reports at --speed max, with the real autopilot or the stand-in;
    cpu pins both processes to that core (None: the scheduler places them)."""
    pin = (lambda: os.sched_setaffinity(0, {cpu})) if cpu is not None else None
    sim = subprocess.Popen([sys.executable, "-m", "sitl", "--instance", str(instance), "--speed", "max",
                            "--scenario", "hover", "--duration", str(seconds)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, preexec_fn=pin)
    if autopilot:
        other = subprocess.Popen([sys.executable, "-m", "autopilot", "--instance", str(instance), "--armed"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, preexec_fn=pin)
    else:
        other = multiprocessing.Process(target=_peer, args=(4560 + instance, cpu), daemon=True)
        other.start()
    try:
        deadline = time.monotonic() + seconds * 20 + 60
        while sim.poll() is None and time.monotonic() < deadline:
            if autopilot and other.poll() is not None:
                sim.terminate()
                return None, "autopilot exited: " + other.stderr.read().strip()[-300:]
            time.sleep(0.1)
        if sim.poll() is None:
            sim.terminate()
        err = sim.communicate()[1]
    finally:
        other.terminate()
    match = SUMMARY.search(err)
    return (float(match.group(1)) if match else None), err.strip().splitlines()[-1] if err.strip() else ""


def main() -> None:
    """Print the round trip, the per-piece costs and the measured speed-ups."""
    logging.getLogger("sitl").setLevel(logging.ERROR)  # the in-process core's motor warnings
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per lockstep run (default 5)")
    ap.add_argument("--instance", type=int, default=199, help="simulator instance to use (default 199)")
    args = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, python {sys.version.split()[0]}")
    port = 14900 + args.instance % 100
    for cpus, where in ((None, "any cores"), ((0, 1), "cores 0 and 1"), ((0, 0), "both on core 0")):
        rtt = udp_round_trip_us(port, cpus)
        print(f"raw loopback UDP round trip (2 processes, 60 B each way), {where:15}: {rtt:7.1f} us")
    print("per control period, in process:")
    costs = piece_costs_us()
    for name, us in costs.items():
        print(f"  {name:44} {us:7.1f} us")
    total = sum(costs.values()) + rtt
    print(f"  {'sum of the pieces + a same-core round trip':44} {total:7.1f} us  -> bound {1000.0 / total:5.1f}x real time")
    for label, real in (("sitl + minimal answering peer", False), ("sitl + python -m autopilot", True)):
        for cpu, where in ((None, "any cores"), (0, "both on core 0")):
            speed, last = sitl_speedup(args.instance, args.seconds, real, cpu)
            shown = f"{speed:5.2f}x real time" if speed is not None else f"not measured ({last})"
            print(f"lockstep at 1 kHz, {label:30} {where:15}: {shown}")

if __name__ == "__main__":
    main()
