"""`qspse case N`: fly one of the paper's scenarios in-process and print its figures."""

from __future__ import annotations

import argparse
import json

from autopilot.control import CONTROLLER_NAMES, DEFAULT_CONTROLLER
from qspse.metrics import ENERGY_THRESHOLD_J, extras, summary
from qspse.scenarios import SCENARIOS, scenario
from qspse.simulate import SETUPS
from qspse.simulate import run as simulate

HELP = "run one paper scenario in-process (1, 2, 2p, 3, noload) and print its metrics"


def parse_gain(text: str) -> tuple[str, float]:
    """'NAME=VALUE' -> (NAME, VALUE) for --gain."""
    name, sep, value = text.partition("=")
    try:
        if not sep:
            raise ValueError
        return name.strip().upper(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=NUMBER, got {text!r}") from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments: case, --controller, --gain NAME=VALUE (repeatable), --json."""
    parser.add_argument(
        "case", choices=list(SCENARIOS), help="scenario: 1 hover, 2 anti-swing, 2p with pulse, 3 spiral, noload"
    )
    parser.add_argument("--controller", choices=CONTROLLER_NAMES, default=DEFAULT_CONTROLLER)
    parser.add_argument(
        "--gain",
        type=parse_gain,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override one gain (names: autopilot.control.gain_defaults)",
    )
    parser.add_argument(
        "--plant",
        choices=list(SETUPS),
        default="paper",
        help="paper: Euler model, forward Euler, torques applied (default); rigid: rigid body, motor lag, rotor speeds",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _fmt(v) -> str:
    return "n/a" if v is None else f"{v:.4g}"


def run(args: argparse.Namespace) -> int:
    """Simulate, then print the summary (text or JSON); 2 on a bad gain."""
    try:
        tr = simulate(scenario(args.case), args.controller, dict(args.gain) or None, args.plant)
    except ValueError as exc:
        print(f"qspse case: {exc}")
        return 2
    s = summary(tr)
    if args.json:
        print(json.dumps(s))
        return 0
    x = extras(tr)
    print(f"{tr.scenario.title}, controller {tr.controller}, plant {args.plant}")
    print("overshoot (m):        " + ", ".join(f"{k} {_fmt(v)}" for k, v in s["overshoot_m"].items()))
    print("max swing (deg):      " + ", ".join(f"{k} {_fmt(v)}" for k, v in s["max_swing_deg"].items()))
    t_est = tr.scenario.estimate_time
    for key, unit in (("cable_force_N", "N"), ("cable_length_m", "m")):
        v = s[key]
        print(
            f"{key.split('_')[1]} at {t_est:g} s ({unit}):".ljust(22)
            + f"estimated {_fmt(v['estimated'])}, actual {_fmt(v['actual'])}"
        )
    print(
        f"adjusting time (s, kinetic energy < {ENERGY_THRESHOLD_J:g} J): "
        + ", ".join(f"{k} {_fmt(v)}" for k, v in s["adjusting_time_s"].items())
    )
    print("phase lag (s):        " + ", ".join(f"{k} {_fmt(v)}" for k, v in s["phase_lag_s"].items()))
    print(f"hold error after 10 s (m): {_fmt(x['hold_error_m'])}; 90 % rise time (s): {_fmt(x['rise_time_s'])}")
    return 0
