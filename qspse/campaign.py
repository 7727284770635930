"""Campaigns: many closed-loop runs of one scenario with varied load, cable, swing, wind and
controller, flown together in batches (numpy over vehicles) on every core.

- A `Campaign` names the scenario and one `Axis` per varied quantity: a fixed value, a
  range (drawn uniformly per run from the seeded generator) or a list of levels (the lists
  are crossed as a full grid and run i takes grid cell i mod the grid size).
- `draws(campaign)` turns it into `Draw`s, one per run; `Draw.scenario` is exactly what the
  single-run path (`qspse.simulate.run`) would fly, wind included.
- `run_campaign` flies them; every run yields the figures of `qspse.metrics.summary`,
  flattened to one row ("overshoot_m.x", ...), and of `qspse.metrics.extras`, computed on
  the fly instead of from a trace.
"""
from __future__ import annotations

import inspect
import itertools
import math
import multiprocessing as mp
import os
import time
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np

from autopilot.control import make_controller
from autopilot.control.batch import batch_controller
from qspse import metrics
from qspse.scenarios import Scenario, scenario
from qspse.simulate import COLUMNS, SETUPS, Trace, run
from sitl.physics import Plant, Wind
from sitl.physics.batch import BatchPlant, euler_rates_from_body_rates, rotors_from_wrench

#: numpy's AVX-512 loops (SVML) give arcsin, arctan2 and power within an ulp of libm but not
#: equal to it, and closed loops amplify an ulp to 1e-6 in 15 s; the workers start with them off
#: (names of numpy 1.x and 2.x; numpy ignores the ones it does not dispatch), which makes the
#: batched runs bit-equal to the single-run path (pure-Python math); it costs about a third of
#: the batched speed (libm's scalar pow instead of the vector one), and the goal still holds.
NUMPY_ENV = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR AVX512F AVX512CD AVX512_SKX "
                                         "AVX512_CLX AVX512_CNL AVX512_KNL AVX512_KNM"}
RISE_FRACTION = 0.9
#: vehicles per batch at most: numpy's per-call cost is spread best around here (bench_inprocess)
#: and the memory stays small (case 3 keeps 10 s of positions per vehicle, 320 kB each)
MAX_BATCH = 500  #: metrics.rise_time_s's default fraction
Progress = Callable[[int, int], None]  #: called with (vehicle-steps done, vehicle-steps in all)


@dataclass(frozen=True)
class Axis:
    """One varied quantity: fixed (one level), a list of grid levels, or a uniform range [low, high]."""

    levels: tuple = ()  #: grid levels (numbers or names); one level = fixed
    low: float | None = None  #: range lower bound (when levels is empty)
    high: float | None = None  #: range upper bound

    @classmethod
    def parse(cls, text: str, kind: type = float) -> Axis:
        """'0.5' fixed, '0.2:1.0' range, '0.3,0.5,0.7' levels (kind converts each item)."""
        text = text.strip()
        if ":" in text and kind is float:
            lo, hi = (float(v) for v in text.split(":"))
            if not lo <= hi:
                raise ValueError(f"range {text!r} needs low <= high")
            return cls(low=lo, high=hi)
        return cls(levels=tuple(kind(v) for v in text.split(",") if v.strip()))

    @property
    def is_range(self) -> bool:
        """True when drawn uniformly from [low, high]."""
        return not self.levels

    def __str__(self) -> str:
        return f"{self.low:g}:{self.high:g}" if self.is_range else ",".join(str(v) for v in self.levels)


@dataclass(frozen=True)
class Campaign:
    """What to fly: a scenario, its duration, and the axes of variation (units in the names)."""

    case: str = "1"
    runs: int = 100
    seed: int = 0
    duration: float | None = None  #: s; None: the scenario's own
    controller: Axis = Axis(levels=("nftsmc",))
    mass: Axis = Axis(low=0.2, high=1.0)  #: load mass, kg
    stiffness: Axis = Axis(low=8.0, high=24.0)  #: cable k, N/m
    damping: Axis = Axis(low=3.0, high=9.0)  #: cable c, N s/m
    swing_deg: Axis = Axis(levels=(0.0,))  #: initial swing magnitude, deg (direction drawn uniformly)
    wind: Axis = Axis(levels=(0.0,))  #: mean horizontal wind speed, m/s (direction drawn uniformly)
    gust: Axis = Axis(levels=(0.0,))  #: gust amplitude per axis, m/s
    gains: dict = field(default_factory=dict)  #: controller gain overrides (MAVLink names)
    setup: str = "paper"  #: plant setup of qspse.simulate.SETUPS: 'paper' (Euler form) or 'rigid'

    def base(self) -> Scenario:
        """The scenario every run starts from, with the campaign's duration; ValueError for a bad case or setup."""
        if self.setup not in SETUPS:
            raise ValueError(f"unknown plant setup {self.setup!r}; known: {', '.join(SETUPS)}")
        sc = scenario(self.case)
        return sc if self.duration is None else replace(sc, duration=self.duration)


#: the numeric axes in draw order, with the Draw field each feeds
NUMERIC_AXES = ("mass", "stiffness", "damping", "swing_deg", "wind", "gust")


@dataclass(frozen=True)
class Draw:
    """One run of a campaign: the controller, load, cable, initial swing and wind it flies with."""

    index: int
    controller: str
    mass: float  #: kg
    stiffness: float  #: N/m
    damping: float  #: N s/m
    swing: tuple[float, float]  #: initial (alpha, beta), rad
    wind_mean: tuple[float, float, float]  #: m/s, world ENU
    gust: float  #: m/s

    def scenario(self, base: Scenario) -> Scenario:
        """The base scenario with this draw's load, cable, initial swing and wind."""
        params = replace(base.params, m=self.mass, k=self.stiffness, c=self.damping)
        return replace(base, params=params, initial={**base.initial, "swing": self.swing}, wind=self.wind())

    def wind(self) -> Wind | None:
        """This draw's wind (gust phases seeded by the run index), or None for still air."""
        if self.gust == 0.0 and not any(self.wind_mean):
            return None
        return Wind(mean=self.wind_mean, gust=self.gust, seed=self.index)

    def row(self) -> dict:
        """The draw as table columns (angles in degrees)."""
        return {"run": self.index, "controller": self.controller, "mass_kg": self.mass,
                "k_N_m": self.stiffness, "c_Ns_m": self.damping,
                "alpha0_deg": math.degrees(self.swing[0]), "beta0_deg": math.degrees(self.swing[1]),
                "wind_e_m_s": self.wind_mean[0], "wind_n_m_s": self.wind_mean[1], "gust_m_s": self.gust}


def draws(c: Campaign) -> list[Draw]:
    """The campaign's runs: grid cells cycled, ranges and directions drawn from the seeded generator."""
    if c.runs < 1:
        raise ValueError("a campaign needs at least one run")
    axes = {"controller": c.controller, **{name: getattr(c, name) for name in NUMERIC_AXES}}
    grid_names = [name for name, ax in axes.items() if not ax.is_range]
    cells = list(itertools.product(*(axes[name].levels for name in grid_names)))
    rng = np.random.default_rng(c.seed)
    drawn = {name: rng.uniform(ax.low, ax.high, c.runs) for name, ax in axes.items() if ax.is_range}
    swing_dir = rng.uniform(0.0, 2.0 * math.pi, c.runs)
    wind_dir = rng.uniform(0.0, 2.0 * math.pi, c.runs)
    out = []
    for i in range(c.runs):
        v = dict(zip(grid_names, cells[i % len(cells)]))
        v.update({name: float(values[i]) for name, values in drawn.items()})
        s, w = math.radians(float(v["swing_deg"])), float(v["wind"])
        out.append(Draw(i, str(v["controller"]), float(v["mass"]), float(v["stiffness"]), float(v["damping"]),
                        (s * math.cos(swing_dir[i]) + 0.0, s * math.sin(swing_dir[i]) + 0.0),  # + 0.0: no -0.0
                        (w * math.cos(wind_dir[i]) + 0.0, w * math.sin(wind_dir[i]) + 0.0, 0.0), float(v["gust"])))
    return out


# --- figures of merit, on the fly ---------------------------------------------------------

def flat(summary: dict) -> dict:
    """A metrics.summary dict flattened to one level ('overshoot_m.x', ...), without case and controller."""
    out = {}
    for key, value in summary.items():
        if key in ("case", "controller"):
            continue
        if isinstance(value, dict):
            out.update({f"{key}.{sub}": v for sub, v in value.items()})
        else:
            out[key] = value
    return out


class OnlineMetrics:
    """The figures of metrics.summary and metrics.extras for N runs of one scenario, accumulated row by row.

    Row i is the state after i steps (as simulate.run records it); each figure follows the
    definition in qspse.metrics and gives the same number without keeping the trace
    (only case 3's phase-lag window, positions only, is kept).
    """

    def __init__(self, sc: Scenario, has_load: np.ndarray, steps: int) -> None:
        self.sc, self.has_load, self.steps, n = sc, has_load, steps, len(has_load)
        self.t = np.arange(steps + 1) * sc.dt
        self.est_row = int(np.argmin(np.abs(self.t - sc.estimate_time)))
        self.hold_from = metrics.HOLD_FROM_S
        self.dmax = np.full((3, n), -np.inf)
        self.dmin = np.full((3, n), np.inf)
        self.hold = np.full(n, -np.inf)
        self.rise_row = np.full(n, -1)
        self.rise_start = self.rise_level = None  # distance to the target at row 0, and 10 % of it
        self.swing_max = np.zeros((2, n))
        self.crossed = np.zeros((2, n), dtype=bool)
        self.last_above = np.full((3, n), -1)
        self.sign0 = self.first = self.last_swing = self.at_estimate = None
        lo, hi = metrics.PHASE_WINDOW_S
        self.window = np.nonzero((self.t >= lo) & (self.t <= hi))[0] if sc.target is None else np.array([], int)
        self.window_xy = np.empty((len(self.window), 4, n))  # x, y, x_ref, y_ref

    def add(self, i: int, pos: np.ndarray, ref_pos: tuple, swing: np.ndarray, length: np.ndarray,
            tension: np.ndarray, est: dict, ke: tuple) -> None:
        """Take row i: positions (3, N), reference, swing (2, N), cable, estimates, kinetic energies."""
        sc = self.sc
        swing = np.where(self.has_load, swing, 0.0)
        if i == 0:
            self.first, self.sign0 = pos.copy(), np.sign(swing)
        if sc.target is not None:
            d = pos - np.reshape(sc.target, (3, 1))
            np.maximum(self.dmax, d, out=self.dmax)
            np.minimum(self.dmin, d, out=self.dmin)
            dist = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            if i == 0:
                self.rise_start = dist
                self.rise_level = (1.0 - RISE_FRACTION) * dist
            self.rise_row = np.where((self.rise_row < 0) & (dist <= self.rise_level), i, self.rise_row)
            if self.t[i] >= self.hold_from:
                e = pos - np.reshape(ref_pos, (3, 1))
                np.maximum(self.hold, np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]), out=self.hold)
        mag = np.abs(swing)
        if sc.swing_after_release:
            self.crossed |= np.sign(swing) != self.sign0
            self.swing_max = np.where(self.crossed, np.maximum(self.swing_max, mag), self.swing_max)
            self.last_swing = mag
        else:
            np.maximum(self.swing_max, mag, out=self.swing_max)
        for j, e in enumerate(ke):
            self.last_above[j] = np.where(e > metrics.ENERGY_THRESHOLD_J, i, self.last_above[j])
        if i == self.est_row:
            self.at_estimate = (est["cable_force"].copy(), tension.copy(), est["cable_length"].copy(), length.copy())
        if self.window.size and self.window[0] <= i <= self.window[-1]:
            k = i - self.window[0]
            self.window_xy[k, 0:2] = pos[0:2]
            self.window_xy[k, 2:4] = np.reshape(ref_pos[0:2], (2, 1))

    def rows(self, controller: str) -> list[dict]:
        """One row per run, keys as flat(metrics.summary(tr)) followed by metrics.extras(tr)."""
        sc, n = self.sc, len(self.has_load)
        target = sc.target
        swing = np.where(self.crossed, self.swing_max, self.last_swing) if sc.swing_after_release else self.swing_max
        swing_deg = np.degrees(swing)
        times = np.where(self.last_above < 0, 0.0, (self.last_above + 1) * self.sc.dt)
        settled = self.last_above != self.steps
        out = []
        for v in range(n):
            load = bool(self.has_load[v])
            row: dict = {}
            for j, a in enumerate("xyz"):
                row[f"overshoot_m.{a}"] = None if target is None else self._overshoot(j, v)
            for j, a in enumerate(("alpha", "beta")):
                row[f"max_swing_deg.{a}"] = float(swing_deg[j, v]) if load else None
            f_est, f_true, l_est, l_true = (float(x[v]) for x in self.at_estimate)
            row["cable_force_N.estimated"] = None if math.isnan(f_est) else f_est
            row["cable_force_N.actual"] = f_true if load else None
            row["cable_length_m.estimated"] = None if math.isnan(l_est) else l_est
            row["cable_length_m.actual"] = l_true if load else None
            for j, kind in enumerate(("position", "swing", "system")):
                ok = target is not None and settled[j, v] and (load or kind != "swing")
                row[f"adjusting_time_s.{kind}"] = float(times[j, v]) if ok else None
            for j, a in enumerate("xy"):
                row[f"phase_lag_s.{a}"] = self._phase_lag(j, v, controller) if target is None else None
            row["hold_error_m"] = float(self.hold[v]) if target is not None and np.isfinite(self.hold[v]) else None
            rises = target is not None and self.rise_start[v] >= 1e-9 and self.rise_row[v] >= 0
            row["rise_time_s"] = float(self.t[self.rise_row[v]]) if rises else None
            row["energy_threshold_J"] = metrics.ENERGY_THRESHOLD_J
            out.append(row)
        return out

    def _overshoot(self, j: int, v: int) -> float:
        """metrics.overshoot of axis j for run v, m."""
        xd = self.sc.target[j]
        span = xd - self.first[j, v]
        if abs(span) < 1e-9:
            return float(max(self.dmax[j, v], -self.dmin[j, v]))
        return float(max(0.0, self.dmax[j, v] if span > 0 else -self.dmin[j, v]))

    def _phase_lag(self, j: int, v: int, controller: str) -> float | None:
        """metrics.phase_lag_s of axis j for run v, on the kept window (s)."""
        data = np.full((len(self.window), len(COLUMNS)), np.nan)
        data[:, COLUMNS.index("t")] = self.t[self.window]
        for k, name in enumerate(("x", "y", "x_ref", "y_ref")):
            data[:, COLUMNS.index(name)] = self.window_xy[:, k, v]
        return metrics.phase_lag_s(Trace(self.sc, controller, data), "xy"[j])


# --- flying -----------------------------------------------------------------------------

def _initial(scenarios: Sequence[Scenario]) -> dict:
    """Keyword arguments of BatchPlant.reset stacking each scenario's Plant.reset arguments."""
    defaults = inspect.signature(Plant.reset).parameters
    keys = set().union(*(sc.initial for sc in scenarios)) - {"t"}
    out = {}
    for key in sorted(keys):
        values = [sc.initial.get(key, defaults[key].default) for sc in scenarios]
        if key == "cable_length" and all(v is None for v in values):
            continue
        out[key] = np.array(values, dtype=float).T
    return out


def fly_batch(base: Scenario, batch: Sequence[Draw], gains: dict | None = None,
              tick: Callable[[int], None] | None = None, setup: str = "paper") -> list[dict]:
    """Fly draws of one controller together on a plant setup of qspse.simulate.SETUPS; one row
    (draw columns + flattened summary) per draw.

    tick(vehicle_steps) is called every 250 steps with the vehicle-steps done since the last call.
    """
    if setup not in SETUPS:
        raise ValueError(f"unknown plant setup {setup!r}; known: {', '.join(SETUPS)}")
    model, integrator = SETUPS[setup]
    scenarios = [d.scenario(base) for d in batch]
    params = [sc.params for sc in scenarios]
    ctrl = batch_controller([make_controller(d.controller, p.vehicle_model, gains) for d, p in zip(batch, params)])
    plant = BatchPlant(params, model=model, integrator=integrator, dt=base.dt, winds=[d.wind() for d in batch],
                       pulses=base.pulses)
    plant.reset(**_initial(scenarios))
    has_load = plant.p.has_load
    dt, steps = base.dt, int(round(base.duration / base.dt))
    acc = OnlineMetrics(base, has_load, steps)
    for i in range(steps + 1):
        ref = base.reference(i * dt)
        rates = plant.body_rates
        swing = plant.swing
        acc.add(i, plant.pos, ref.pos, swing, plant.cable_length, plant.tension, ctrl.estimates(),
                plant.kinetic_energy(rates))
        if i == steps:
            break
        euler = plant.euler
        thrust, torque = ctrl.update(plant.pos, plant.vel, euler, euler_rates_from_body_rates(euler, rates),
                                     swing, has_load, ref, dt)
        if setup == "paper":
            plant.step_wrench(thrust, torque)
        else:  # as simulate.run: the command through the allocation to four clamped rotor speeds
            plant.step_rotors(rotors_from_wrench(plant.p, thrust, torque))
        if tick is not None and (i + 1) % 250 == 0:
            tick(250 * len(batch))
    if tick is not None:
        tick((steps % 250) * len(batch))
    return [{**d.row(), **row} for d, row in zip(batch, acc.rows(ctrl.name))]


def fly_single(base: Scenario, d: Draw, gains: dict | None = None, setup: str = "paper") -> dict:
    """One draw through the single-run path (qspse.simulate.run, metrics.summary and metrics.extras)."""
    tr = run(d.scenario(base), d.controller, gains, setup)
    return {**d.row(), **flat(metrics.summary(tr)), **metrics.extras(tr)}


_counter = None


def _init_worker(counter) -> None:
    """Pool initializer: keep the shared progress counter."""
    global _counter
    _counter = counter


def _tick(n: int) -> None:
    """Add n vehicle-steps to the shared progress counter."""
    with _counter.get_lock():
        _counter.value += n


def _job(args: tuple) -> list[dict]:
    """A pool task: fly a batch of draws of one controller."""
    c, batch = args  # the Campaign travels, not its Scenario (whose reference is a closure)
    return fly_batch(c.base(), batch, c.gains, _tick, c.setup)


def run_campaign(c: Campaign, workers: int | None = None, progress: Progress | None = None) -> list[dict]:
    """Fly every draw of c on `workers` processes (default: every core); rows ordered by run."""
    base, all_draws = c.base(), draws(c)
    workers = workers or os.cpu_count() or 1
    jobs = []
    for name in sorted({d.controller for d in all_draws}):
        # ValueError for an unknown law or gain, or a law without a batched form, before any work
        batch_controller([make_controller(name, base.params.vehicle_model, c.gains)])
        group = [d for d in all_draws if d.controller == name]
        # about `workers` jobs in all: a batch's cost is mostly per step, not per vehicle
        chunks = max(1, round(workers * len(group) / len(all_draws)))
        size = min(math.ceil(len(group) / chunks), MAX_BATCH)
        jobs += [(c, group[i:i + size]) for i in range(0, len(group), size)]
    total = len(all_draws) * int(round(base.duration / base.dt))
    ctx = mp.get_context("spawn")
    counter = ctx.Value("q", 0)
    saved = {k: os.environ.get(k) for k in NUMPY_ENV}
    os.environ.update(NUMPY_ENV)  # inherited by the spawned workers only: numpy reads it on import
    try:
        with ctx.Pool(min(workers, len(jobs)), initializer=_init_worker, initargs=(counter,)) as pool:
            pending = pool.map_async(_job, jobs, chunksize=1)
            while not pending.ready():
                pending.wait(0.25)
                if progress is not None:
                    progress(counter.value, total)
            results = pending.get()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    if progress is not None:
        progress(total, total)
    return sorted((row for rows in results for row in rows), key=lambda r: r["run"])


def timed_campaign(c: Campaign, workers: int | None = None, progress: Progress | None = None) -> tuple[list[dict], float]:
    """run_campaign and its wall time, s."""
    t0 = time.perf_counter()
    rows = run_campaign(c, workers, progress)
    return rows, time.perf_counter() - t0


# --- the table ----------------------------------------------------------------------------

#: the figures the Markdown summary and the plots show
KEY_FIGURES = ("overshoot_m.x", "overshoot_m.y", "overshoot_m.z", "max_swing_deg.alpha", "max_swing_deg.beta",
               "adjusting_time_s.system", "hold_error_m", "phase_lag_s.x", "cable_force_N.estimated",
               "cable_force_N.actual")


def markdown_summary(rows: Sequence[dict], c: Campaign, wall_s: float | None = None) -> str:
    """Markdown: the campaign's axes, then per controller the mean, median, p95 and max of each key figure."""
    lines = [f"# Campaign: case {c.case}, {len(rows)} runs, seed {c.seed}, plant {c.setup}", ""]
    axes = {"controller": c.controller, **{n: getattr(c, n) for n in NUMERIC_AXES}}
    lines += ["| axis | values |", "|---|---|"] + [f"| {k} | {v} |" for k, v in axes.items()]
    if wall_s is not None:
        lines += ["", f"Wall time {wall_s:.1f} s. Adjusting time: last time the kinetic energy exceeds "
                  f"{metrics.ENERGY_THRESHOLD_J:g} J (empty: not settled)."]
    for name in sorted({r["controller"] for r in rows}):
        group = [r for r in rows if r["controller"] == name]
        lines += ["", f"## {name} ({len(group)} runs)", "", "| figure | runs | mean | median | p95 | max |",
                  "|---|---|---|---|---|---|"]
        for key in KEY_FIGURES:
            v = np.array([r[key] for r in group if r.get(key) is not None], dtype=float)
            v = v[np.isfinite(v)]
            if v.size == 0:
                continue
            lines.append(f"| {key} | {v.size} | {v.mean():.4g} | {np.median(v):.4g} | "
                         f"{np.percentile(v, 95):.4g} | {v.max():.4g} |")
    return "\n".join(lines) + "\n"
