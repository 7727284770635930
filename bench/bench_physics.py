"""Physics steps per second for each attitude model and integrator (prints figures, asserts nothing).

Run: python bench/bench_physics.py [--seconds S]
"""

from __future__ import annotations

import argparse
import time

from sitl.physics import Plant, PlantParams
from sitl.physics.integrators import INTEGRATORS


def steps_per_second(model: str, integrator: str, inputs: str, seconds: float) -> float:
    """Plant steps per wall-clock second, hovering with the load swinging."""
    p = PlantParams()
    plant = Plant(p, model=model, integrator=integrator, ground=True)
    plant.reset(pos=(0.0, 0.0, 2.0), swing=(0.2, 0.1))
    thrust, zero = (p.M + p.m) * p.g, (0.0, 0.0, 0.0)
    w = (p.hover_speed,) * 4
    step = (lambda: plant.step_wrench(thrust, zero)) if inputs == "wrench" else (lambda: plant.step_rotors(w))
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(1000):
            step()
        n += 1000
    return n / (time.perf_counter() - t0)


def main() -> None:
    """Print a table of steps/s for every model, integrator and input kind."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=1.0, help="wall time per configuration")
    args = ap.parse_args()
    print(f"{'model':6} {'integrator':14} {'inputs':7} {'steps/s':>10} {'x real time @1kHz':>18}")
    for model in ("euler", "rigid"):
        for integrator in INTEGRATORS:
            for inputs in ("wrench", "rotors"):
                rate = steps_per_second(model, integrator, inputs, args.seconds)
                print(f"{model:6} {integrator:14} {inputs:7} {rate:10.0f} {rate / 1000:18.1f}")


if __name__ == "__main__":
    main()
