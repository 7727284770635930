"""Physics steps per second for each attitude model and integrator (prints figures, asserts nothing); with
--callgrind, the CPU instructions of one simulator physics step (`Plant.step_rotors` of `qspse up`'s case 1 plant:
rigid model, semi-implicit, load swinging), counted by valgrind's callgrind (load-independent), for this tree and,
with --reference TREE, another tree counted the same way.

Run: python bench/bench_physics.py [--seconds S]
     python bench/bench_physics.py --callgrind [--reference /work/ref]   # compiled where the tree is built;
                                                                        # QSPSE_PURE=1 counts the source
"""

from __future__ import annotations

import argparse
import os
import shutil
import time


def steps_per_second(model: str, integrator: str, inputs: str, seconds: float) -> float:
    """Plant steps per wall-clock second, hovering with the load swinging."""
    from sitl.physics import Plant, PlantParams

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


def _child(steps: int) -> None:
    """Step the simulator's case 1 plant `steps` times with rotor commands about hover (what callgrind counts)."""
    from sitl.options import SimOptions
    from sitl.scenario import build_plant

    plant = build_plant(SimOptions(scenario="case1"))
    h = plant.params.hover_speed
    commands = [(h + 3.0, h - 2.0, h + 1.0, h - 1.5), (h - 1.0, h + 2.5, h - 0.5, h + 1.0)]
    step = plant.step_rotors
    for i in range(200 + steps):
        step(commands[(i // 50) % 2])


def count(tree: str, steps: int) -> int:
    """Instructions callgrind counts for the whole child run of `steps` steps from tree."""
    from frame_instructions import callgrind_count  # bench/ is on the path of a script run from it

    return callgrind_count(os.path.abspath(__file__), tree, "--child", str(steps))


def main() -> None:
    """Print a table of steps/s for every model, integrator and input kind, or the callgrind counts."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=1.0, help="wall time per configuration")
    ap.add_argument("--callgrind", action="store_true", help="instructions per simulator physics step instead")
    ap.add_argument("--reference", metavar="TREE", help="--callgrind: another source tree counted the same way")
    ap.add_argument("--short", type=int, default=1000, help="--callgrind: steps of the shorter run")
    ap.add_argument("--long", type=int, default=6000, help="--callgrind: steps of the longer run")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        _child(args.child)
        return
    if args.callgrind:
        if shutil.which("valgrind") is None:
            print("valgrind not found (apt-get install valgrind)")
            return
        here = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
        trees = [("this tree", here)] + ([("reference", os.path.abspath(args.reference))] if args.reference else [])
        pure = ", QSPSE_PURE=1" if os.environ.get("QSPSE_PURE") == "1" else ""
        for name, tree in trees:
            per_step = (count(tree, args.long) - count(tree, args.short)) / (args.long - args.short)
            print(f"{name:10} ({tree}{pure}): {per_step:,.0f} instructions per Plant.step_rotors (case 1, rigid)")
        return
    from sitl.physics.integrators import INTEGRATORS

    print(f"{'model':6} {'integrator':14} {'inputs':7} {'steps/s':>10} {'x real time @1kHz':>18}")
    for model in ("euler", "rigid"):
        for integrator in INTEGRATORS:
            for inputs in ("wrench", "rotors"):
                rate = steps_per_second(model, integrator, inputs, args.seconds)
                print(f"{model:6} {integrator:14} {inputs:7} {rate:10.0f} {rate / 1000:18.1f}")


if __name__ == "__main__":
    main()
