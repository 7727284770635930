"""In-process speed of the single-run and the campaign paths: prints figures, asserts nothing.

1. Closed loop plant + NFTSMC, 1 kHz, case 1 (15 s): steps per second of the single-run path
   (`qspse.simulate.run`: the one closed loop, recording every step) and of the bare loop (no recording; the
   measurement from `Plant.sensors`, a Measurement and a Command every step), next
   to RotorPy 3 flying its own quadrotor (Crazyflie parameters) with its SE3 controller to a
   hover point at 1 kHz, measured in the same run (skipped, with the reason, if rotorpy is absent).
2. Batched plant + controller: vehicle-steps per second for N vehicles in one process.
3. A campaign of --runs runs of case 1, 15 s at 1 kHz, on every core (goal: 1000 in 60 s),
   and the largest difference of its figures from the single-run path on --check draws.
4. With --profile: where the time goes (cProfile, top functions) in 1 and 2.

Run: python bench/bench_inprocess.py [--runs 1000] [--seconds 15] [--check 3] [--profile]
(QSPSE_PURE=1 in front: the same figures of the Python source, without the mypyc build)
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import resource
import time
from dataclasses import replace

import numpy as np

from autopilot.control import Measurement, make_controller
from common.build import compiled
from qspse.campaign import Campaign, draws, fly_batch, fly_single, timed_campaign
from qspse.scenarios import scenario
from qspse.simulate import make_plant, run


def single_path_rate(seconds: float) -> float:
    """Steps/s of qspse.simulate.run on case 1 for `seconds` of flight (records every step)."""
    sc = replace(scenario("1"), duration=seconds)
    t0 = time.perf_counter()
    run(sc, "nftsmc")
    return round(seconds / sc.dt) / (time.perf_counter() - t0)


def bare_loop(seconds: float) -> float:
    """Steps/s of the closed loop alone (plant step, measurement from Plant.sensors, NFTSMC update), case 1."""
    sc = replace(scenario("1"), duration=seconds)
    plant, ctrl = make_plant(sc), make_controller("nftsmc", sc.params.vehicle_model)
    ref, dt, steps = sc.reference(0.0), sc.dt, round(seconds / sc.dt)
    t0 = time.perf_counter()
    for i in range(steps):
        cmd = ctrl.update(Measurement(i * dt, *plant.sensors()), ref, dt)
        plant.step_wrench(cmd.thrust, cmd.torque)
    return steps / (time.perf_counter() - t0)


def rotorpy_rate(seconds: float) -> tuple[float | None, str]:
    """Steps/s of RotorPy 3: Multirotor + SE3Control to a hover point at 1 kHz; (None, why) if unavailable."""
    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.trajectories.hover_traj import HoverTraj
        from rotorpy.vehicles.crazyflie_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError as exc:
        return None, f"rotorpy not importable ({exc}); pip install rotorpy"
    vehicle = Multirotor(quad_params)
    controller = SE3Control(quad_params)
    traj = HoverTraj(x0=np.array([0.5, 0.5, 1.0]))
    state = dict(vehicle.initial_state)
    dt, steps = 0.001, round(seconds / 0.001)
    t0 = time.perf_counter()
    for i in range(steps):
        t = i * dt
        state = vehicle.step(state, controller.update(t, state, traj.update(t)), dt)
    rate = steps / (time.perf_counter() - t0)
    err = float(np.linalg.norm(state["x"] - np.array([0.5, 0.5, 1.0])))
    return rate, f"RotorPy 3 Multirotor (crazyflie) + SE3Control to hover (0.5, 0.5, 1), final error {err:.3f} m"


def batch_rate(n: int, seconds: float) -> float:
    """Vehicle-steps/s of fly_batch (run_batch and the figures) with n vehicles of case 1 in this process."""
    c = Campaign(runs=n, duration=seconds)
    t0 = time.perf_counter()
    fly_batch(c.base(), draws(c))
    return n * round(seconds / 0.001) / (time.perf_counter() - t0)


def profile(label: str, fn, top: int = 14) -> None:
    """Print the top functions by own time of fn()."""
    prof = cProfile.Profile()
    prof.runcall(fn)
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(top)
    lines = [ln for ln in out.getvalue().splitlines() if ln.strip()]
    print(f"\n-- cProfile: {label} --")
    print("\n".join(lines[2 : top + 6]))


def main() -> None:
    """Print every figure of the in-process speed goals."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=1000, help="campaign runs (default 1000)")
    ap.add_argument("--seconds", type=float, default=15.0, help="flight seconds per run (default 15)")
    ap.add_argument("--rotorpy-seconds", type=float, default=2.0, help="RotorPy flight seconds timed (default 2)")
    ap.add_argument("--check", type=int, default=3, help="campaign draws re-flown on the single path (default 3)")
    ap.add_argument("--profile", action="store_true", help="cProfile the single loop and a batch")
    args = ap.parse_args()
    print(
        f"machine: {os.cpu_count()} cores; numpy {np.__version__}; "
        f"{'compiled with mypyc' if compiled() else 'pure Python (QSPSE_PURE=1 or not compiled)'}"
    )

    single = single_path_rate(args.seconds)
    bare = bare_loop(args.seconds)
    rp, rp_note = rotorpy_rate(args.rotorpy_seconds)
    print("\n1. closed loop, plant + NFTSMC, 1 kHz, case 1")
    print(f"   qspse.simulate.run (records every step): {single:10,.0f} steps/s  ({single / 1000:.1f}x real time)")
    print(f"   bare loop (plant + measurement + NFTSMC): {bare:9,.0f} steps/s  ({bare / 1000:.1f}x real time)")
    if rp is None:
        print(f"   RotorPy: {rp_note}")
    else:
        print(f"   {rp_note}: {rp:,.0f} steps/s")
        print(f"   ratio to RotorPy: simulate.run {single / rp:.1f}x, bare loop {bare / rp:.1f}x (goal 100x)")

    print("\n2. batched plant + NFTSMC in one process (vehicle-steps/s; 1 s flights)")
    for n in (1, 10, 100, 500, 1000):
        r = batch_rate(n, 1.0)
        print(f"   N = {n:5d}: {r:12,.0f} vehicle-steps/s  ({r / n:9,.0f} steps/s per vehicle)")

    c = Campaign(runs=args.runs, duration=args.seconds)
    rows, wall = timed_campaign(c)
    steps = args.runs * round(args.seconds / 0.001)
    print(f"\n3. campaign: {args.runs} runs of case 1, {args.seconds:g} s at 1 kHz, {os.cpu_count()} workers")
    print(
        f"   wall {wall:.1f} s (goal: 1000 x 15 s in 60 s), {steps / wall:,.0f} vehicle-steps/s, "
        f"{steps / wall / single:.0f}x the single-run path"
    )
    worst = 0.0
    base = c.base()
    for d, row in list(zip(draws(c), rows))[: args.check]:
        want = fly_single(base, d)
        worst = max([worst] + [abs(v - row[k]) for k, v in want.items() if isinstance(v, float) and row[k] is not None])
    worker_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(
        f"   peak resident memory of a campaign worker: {worker_mib:.0f} MiB; this process: "
        f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB"
    )
    print(f"   largest difference from the single-run path over {args.check} draws: {worst:.3g} (goal 1e-9)")

    if args.profile:
        profile("bare single loop, 3 s", lambda: bare_loop(3.0))
        profile("batch of 500, 1 s", lambda: batch_rate(500, 1.0))


if __name__ == "__main__":
    main()
