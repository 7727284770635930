"""`qspse campaign`: fly many runs of a scenario with varied load, cable, swing, wind and
controller, on every core, and write the metrics table (CSV + Markdown) and plots (PNG)."""
from __future__ import annotations

import argparse
import csv
import os
import sys
import time
from pathlib import Path

from qspse.campaign import DEFAULT_AXES, KEY_FIGURES, NUMERIC_AXES, Axis, Campaign, markdown_summary, timed_campaign

HELP = "fly a campaign of runs (grids or seeded random draws) in-process on every core; write table and plots"

#: option name, Campaign field, help
_AXIS_OPTIONS = (
    ("--mass", "mass", "load mass, kg"),
    ("--stiffness", "stiffness", "cable stiffness k, N/m"),
    ("--damping", "damping", "cable damping c, N s/m"),
    ("--swing", "swing_deg", "initial swing magnitude, deg (direction drawn uniformly)"),
    ("--wind", "wind", "mean horizontal wind speed, m/s (direction drawn uniformly)"),
    ("--gust", "gust", "gust amplitude per axis, m/s"),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `qspse campaign`."""
    d = Campaign()
    parser.add_argument("--runs", type=int, default=d.runs, help=f"number of runs (default {d.runs})")
    parser.add_argument("--case", default=d.case, help="scenario: 1, 2, 2p, 3, noload (default 1)")
    parser.add_argument("--duration", type=float, default=None, help="seconds per run (default: the scenario's, 15)")
    parser.add_argument("--seed", type=int, default=d.seed, help="seed of the random draws (default 0)")
    parser.add_argument("--controller", default=str(d.controller),
                        help="controller name or comma list crossed as a grid (default nftsmc; nftsmc, lsmc, pid-lqr, energy)")
    for opt, name, text in _AXIS_OPTIONS:
        default = (f"the scenario's where it sets its own, else {DEFAULT_AXES[name]}" if name in DEFAULT_AXES
                   else "the scenario's")
        parser.add_argument(opt, default=None,
                            help=f"{text}: V fixed, LO:HI uniform range, A,B,C grid levels (default {default})")
    parser.add_argument("--plant", choices=["paper", "rigid"], default="paper",
                        help="plant setup: paper (Euler form, forward Euler, torques; default) or rigid "
                             "(quaternion rigid body, motor lag, semi-implicit, rotor speeds through the allocation)")
    parser.add_argument("--gain", action="append", default=[], metavar="NAME=VALUE",
                        help="controller gain override by MAVLink name, repeatable (e.g. NFT_XY_K=2)")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: every core)")
    parser.add_argument("--out", default="campaign-out", help="output folder (default ./campaign-out)")
    parser.add_argument("--no-plots", action="store_true", help="write the tables only")


def _campaign(args: argparse.Namespace) -> Campaign:
    """The Campaign the options describe (an axis not given stays the scenario's); ValueError with the option at fault."""
    axes = {}
    for opt, name, _ in _AXIS_OPTIONS:
        text = getattr(args, opt[2:])
        if text is None:
            continue
        try:
            axes[name] = Axis.parse(text)
        except ValueError as exc:
            raise ValueError(f"{opt}: {exc}") from None
    gains = {}
    for item in args.gain:
        key, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--gain {item!r}: expected NAME=VALUE")
        gains[key.strip().upper()] = float(value)
    if args.duration is not None and not args.duration > 0.0:
        raise ValueError("--duration must be > 0")
    return Campaign(case=args.case, runs=args.runs, seed=args.seed, duration=args.duration,
                    controller=Axis.parse(args.controller, str), gains=gains, setup=args.plant, **axes)


class ProgressBar:
    """A one-line progress bar on stderr: percentage, runs-equivalent done, elapsed and remaining time."""

    def __init__(self, runs: int, width: int = 30) -> None:
        self.runs, self.width, self.t0, self.last = runs, width, time.perf_counter(), -1.0

    def __call__(self, done: int, total: int) -> None:
        """Redraw for `done` of `total` vehicle-steps."""
        frac = done / total if total else 1.0
        if frac == self.last or (frac < 1.0 and frac - self.last < 0.005):
            return
        self.last = frac
        elapsed = time.perf_counter() - self.t0
        eta = elapsed * (1.0 - frac) / frac if frac > 0.0 else float("nan")
        bar = "#" * int(frac * self.width)
        sys.stderr.write(f"\r[{bar:<{self.width}}] {frac:6.1%} {frac * self.runs:7.1f}/{self.runs} runs "
                         f"{elapsed:6.1f} s elapsed, {eta:5.1f} s left ")
        if frac >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()


def write_csv(rows: list[dict], path: Path) -> None:
    """Every run's draw and figures, one line each (empty cell: not applicable)."""
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in rows)


def write_plots(rows: list[dict], c: Campaign, out: Path) -> list[Path]:
    """figures.png: each key figure against each varied axis, per controller; histograms.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = {"mass": "mass_kg", "stiffness": "k_N_m", "damping": "c_Ns_m", "swing_deg": "alpha0_deg",
               "wind": "wind_e_m_s", "gust": "gust_m_s"}
    axes = c.axes()
    varied = [columns[n] for n in NUMERIC_AXES if axes[n] is not None and (axes[n].is_range or len(axes[n].levels) > 1)]
    figures = [k for k in KEY_FIGURES if any(r.get(k) is not None for r in rows)]
    controllers = sorted({r["controller"] for r in rows})
    paths = []
    if varied and figures:
        fig, axs = plt.subplots(len(figures), len(varied), figsize=(3.2 * len(varied), 2.4 * len(figures)),
                                squeeze=False)
        for i, key in enumerate(figures):
            for j, col in enumerate(varied):
                ax = axs[i][j]
                for name in controllers:
                    pts = [(r[col], r[key]) for r in rows if r["controller"] == name and r.get(key) is not None]
                    if pts:
                        ax.scatter(*zip(*pts), s=4, label=name)
                ax.set_xlabel(col if i == len(figures) - 1 else "")
                ax.set_ylabel(key if j == 0 else "")
        axs[0][0].legend(fontsize="small")
        fig.tight_layout()
        paths.append(out / "figures.png")
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)
    if figures:
        fig, axs = plt.subplots(1, len(figures), figsize=(3.0 * len(figures), 2.6), squeeze=False)
        for ax, key in zip(axs[0], figures):
            for name in controllers:
                v = [r[key] for r in rows if r["controller"] == name and r.get(key) is not None]
                if v:
                    ax.hist(v, bins=30, alpha=0.6, label=name)
            ax.set_title(key, fontsize="small")
        axs[0][0].legend(fontsize="small")
        fig.tight_layout()
        paths.append(out / "histograms.png")
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)
    return paths


def run(args: argparse.Namespace) -> int:
    """Fly the campaign, write metrics.csv, summary.md and the plots into --out; 2 on bad options."""
    try:
        c = _campaign(args)
        c.base()
    except ValueError as exc:
        print(f"qspse campaign: {exc}", file=sys.stderr)
        return 2
    workers = args.workers or os.cpu_count() or 1
    print(f"campaign: case {c.case}, {c.runs} runs of {c.base().duration:g} s, plant {c.setup}, {workers} workers",
          file=sys.stderr)
    try:
        rows, wall = timed_campaign(c, workers, ProgressBar(c.runs))
    except ValueError as exc:
        print(f"qspse campaign: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out / "metrics.csv")
    (out / "summary.md").write_text(markdown_summary(rows, c, wall))
    written = [out / "metrics.csv", out / "summary.md"]
    if not args.no_plots:
        written += write_plots(rows, c, out)
    steps = c.runs * round(c.base().duration / c.base().dt)
    print(f"{c.runs} runs in {wall:.1f} s ({steps / wall:,.0f} vehicle-steps/s); wrote "
          + ", ".join(str(p) for p in written))
    return 0
