"""Closed-loop speed of the in-process runner: steps per second for each controller (prints figures).

Usage: python bench/bench_closed_loop.py [--case 1] [--repeat 3]
Reports, per controller, the whole closed loop (qspse.simulate.run: plant step, measurement,
controller, recording) and the controller's update alone on recorded measurements.
"""

from __future__ import annotations

import argparse
import time

from autopilot.control import CONTROLLER_NAMES, Measurement, make_controller
from qspse.scenarios import scenario
from qspse.simulate import make_plant, run


def controller_rate(name: str, case: str, steps: int) -> float:
    """Controller updates per second on measurements recorded from the scenario's plant."""
    sc = scenario(case)
    plant = make_plant(sc)
    meas = [
        Measurement(i * sc.dt, plant.pos, plant.vel, plant.euler, plant.body_rates, plant.swing) for i in range(100)
    ]
    ref = sc.reference(0.0)
    ctrl = make_controller(name, sc.params.vehicle_model)
    t0 = time.perf_counter()
    for i in range(steps):
        ctrl.update(meas[i % 100], ref, sc.dt)
    return steps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="1")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    sc = scenario(args.case)
    steps = int(round(sc.duration / sc.dt))
    print(f"case {args.case}: {steps} steps of {sc.dt * 1e3:g} ms per run, best of {args.repeat}")
    print(f"{'controller':<10} {'closed loop steps/s':>20} {'controller only updates/s':>27}")
    for name in CONTROLLER_NAMES:
        best = min(_timed(lambda name=name: run(sc, name)) for _ in range(args.repeat))
        print(f"{name:<10} {steps / best:>20,.0f} {controller_rate(name, args.case, steps):>27,.0f}")


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
