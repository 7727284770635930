"""Campaigns: many closed-loop runs of one scenario with varied load, cable, swing, wind and
controller, flown together in batches (numpy over vehicles) on every core.

- A `Campaign` names the scenario and one `Axis` per varied quantity: a fixed value, a
  range (drawn uniformly per run from the seeded generator) or a list of levels (the lists
  are crossed as a full grid and run i takes grid cell i mod the grid size).
- `draws(campaign)` turns it into `Draw`s, one per run; `Draw.scenario` is exactly what the
  single-run path (`qspse.simulate.run`) would fly, wind included.
- An axis left None is not varied by the user: the scenario's own value where the scenario
  sets one (case 2's release swing, noload's m = 0, its wind), else the campaign's default
  range (`DEFAULT_AXES`: the load and cable around the paper's values).
- `run_campaign` flies them in batches through `qspse.simulate.run_batch` (the closed loop of
  `qspse case`); every run yields the figures of `qspse.metrics.summary`, flattened to one row
  ("overshoot_m.x", ...), and of `qspse.metrics.extras`, by the same functions as a single run.
"""

from __future__ import annotations

import gc
import inspect
import itertools
import math
import multiprocessing as mp
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import cast

import numpy as np

from autopilot.control import make_controller
from autopilot.control.batch import batch_controller
from common.numpy_env import NUMPY_ENV
from common.sensors import SENSOR_SETS
from qspse import metrics
from qspse.scenarios import Scenario, scenario
from qspse.simulate import BATCH_COLUMNS, run, run_batch, setup_of
from sitl.physics import Plant, PlantParams, Wind
from sitl.physics.integrators import stable_substeps

#: vehicles per batch at most: numpy's fixed cost per call (about 0.75 ms a step of the closed loop) is then
#: an eighth of a step; 2500 flies 1.2x the vehicle-steps per CPU-s of 1000 (docs/campaigns.md, "Speed")
MAX_BATCH = 2500
#: memory a batch's kept columns may take, bytes (15 s at 1 kHz: 1.08 MB per vehicle, MAX_BATCH fit)
BATCH_BYTES = 2816 * 2**20
#: batches per controller at least when the batch size is not given: two, so both cores of a 2-core machine
#: get work (1000 runs x 15 s: 25.6 s in two batches of 500 against 40.1 s in four of 250, same metrics)
MIN_BATCHES = 2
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
        try:
            if ":" in text and kind is float:
                lo, hi = (float(v) for v in text.split(":"))
                if not (math.isfinite(lo) and math.isfinite(hi)):
                    raise ValueError
            else:
                levels = tuple(kind(v.strip()) for v in text.split(",") if v.strip())
        except ValueError:
            raise ValueError(f"{text!r} is not V, LO:HI or A,B,C") from None
        if ":" in text and kind is float:
            if not lo <= hi:
                raise ValueError(f"range {text!r} is empty: it needs low <= high")
            return cls(low=lo, high=hi)
        if not levels:
            raise ValueError(f"{text!r} gives no value")
        return cls(levels=levels)

    @property
    def is_range(self) -> bool:
        """True when drawn uniformly from [low, high]."""
        return not self.levels

    def __str__(self) -> str:
        return f"{self.low:g}:{self.high:g}" if self.is_range else ",".join(str(v) for v in self.levels)

    def to_json(self) -> dict:
        """The axis as JSON-ready data (levels a list; range bounds exact)."""
        return {"levels": list(self.levels), "low": self.low, "high": self.high}

    @classmethod
    def from_json(cls, data: dict) -> Axis:
        """The axis of to_json."""
        return cls(levels=tuple(data["levels"]), low=data["low"], high=data["high"])


#: the numeric axes in draw order, with the Draw field each feeds
NUMERIC_AXES = ("mass", "stiffness", "damping", "swing_deg", "wind", "gust", "alpha_deg", "beta_deg", "length")
#: what the load and cable axes default to when the scenario keeps the paper's values (PlantParams)
DEFAULT_AXES = {
    "mass": Axis(low=0.2, high=1.0),
    "stiffness": Axis(low=8.0, high=24.0),
    "damping": Axis(low=3.0, high=9.0),
}
_LATER_AXES = ("alpha_deg", "beta_deg", "length")  #: axes added after campaign.json's format was fixed
_PARAM_OF = {"mass": "m", "stiffness": "k", "damping": "c"}  #: axis -> PlantParams field (drawn by default)


@dataclass(frozen=True)
class Campaign:
    """What to fly: a scenario, its duration, and the axes of variation (units in the names).

    A numeric axis left None is the scenario's own: its initial swing, wind, gusts and cable length L0;
    its load and cable k, c where it sets them (noload: m = 0), else the ranges of DEFAULT_AXES.
    swing_deg draws a magnitude in a uniform direction; alpha_deg and beta_deg set the two swing
    angles one by one (the other stays the scenario's); swing_deg excludes them."""

    case: str = "1"
    runs: int = 100
    seed: int = 0
    duration: float | None = None  #: s; None: the scenario's own
    controller: Axis = Axis(levels=("nftsmc",))
    mass: Axis | None = None  #: load mass, kg
    stiffness: Axis | None = None  #: cable k, N/m
    damping: Axis | None = None  #: cable c, N s/m
    swing_deg: Axis | None = None  #: initial swing magnitude, deg (direction drawn uniformly)
    wind: Axis | None = None  #: mean horizontal wind speed, m/s (direction drawn uniformly)
    gust: Axis | None = None  #: gust amplitude per axis, m/s
    alpha_deg: Axis | None = None  #: initial swing alpha (about the world y axis), deg
    beta_deg: Axis | None = None  #: initial swing beta, deg
    length: Axis | None = None  #: unstretched cable length L0, m
    gains: dict = field(default_factory=dict)  #: controller gain overrides (MAVLink names)
    setup: str = "paper"  #: plant setup of qspse.simulate.SETUPS: 'paper' (Euler form) or 'rigid'
    sensors: str = "typical"  #: measurement errors of common.sensors.SENSOR_SETS: 'typical' or 'ideal' (the paper's)

    def base(self) -> Scenario:
        """The scenario every run starts from, with the campaign's duration and sensors; ValueError for a bad
        case, setup or sensor set."""
        setup_of(self.setup)
        if self.sensors not in SENSOR_SETS:
            raise ValueError(f"unknown sensor set {self.sensors!r}; known: {', '.join(SENSOR_SETS)}")
        sc = replace(scenario(self.case), sensors=SENSOR_SETS[self.sensors])
        return sc if self.duration is None else replace(sc, duration=self.duration)

    def axes(self, base: Scenario | None = None) -> dict[str, Axis | None]:
        """Every axis as flown, controller first: the given ones; for load and cable left None the
        scenario's (self.base(), or base) value when it sets its own, else DEFAULT_AXES; None: the
        scenario's swing, wind or cable length."""
        params, paper = (self.base() if base is None else base).params, PlantParams()
        out: dict[str, Axis | None] = {"controller": self.controller}
        for name in NUMERIC_AXES:
            given = getattr(self, name)
            if given is None and name in _PARAM_OF:
                value = getattr(params, _PARAM_OF[name])
                given = DEFAULT_AXES[name] if value == getattr(paper, _PARAM_OF[name]) else Axis(levels=(value,))
            out[name] = given
        return out

    def to_json(self) -> dict:
        """The campaign as JSON-ready data; from_json gives it back equal."""
        out: dict = {
            "case": self.case,
            "runs": self.runs,
            "seed": self.seed,
            "duration": self.duration,
            "controller": self.controller.to_json(),
            "gains": dict(sorted(self.gains.items())),
            "setup": self.setup,
            "sensors": self.sensors,
        }
        for name in NUMERIC_AXES:
            axis = getattr(self, name)
            if axis is not None or name not in _LATER_AXES:  # a campaign.json of before them stays resumable
                out[name] = None if axis is None else axis.to_json()
        return out

    @classmethod
    def from_json(cls, data: dict) -> Campaign:
        """The campaign of to_json."""
        axes = {name: None if data.get(name) is None else Axis.from_json(data[name]) for name in NUMERIC_AXES}
        return cls(
            case=data["case"],
            runs=data["runs"],
            seed=data["seed"],
            duration=data["duration"],
            controller=Axis.from_json(data["controller"]),
            gains=dict(data["gains"]),
            setup=data["setup"],
            sensors=data.get("sensors", "ideal"),  # a campaign.json of before the sensor sets flew ideal ones
            **axes,
        )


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
    length: float = PlantParams().L0  #: unstretched cable length L0, m

    def scenario(self, base: Scenario) -> Scenario:
        """The base scenario with this draw's load, cable, initial swing and wind."""
        params = replace(base.params, m=self.mass, k=self.stiffness, c=self.damping, L0=self.length)
        return replace(
            base, params=params, initial={**base.initial, "swing": self.swing}, wind=self.wind(), sensor_seed=self.index
        )

    def wind(self) -> Wind | None:
        """This draw's wind (gust phases seeded by the run index), or None for still air."""
        if self.gust == 0.0 and not any(self.wind_mean):
            return None
        return Wind(mean=self.wind_mean, gust=self.gust, seed=self.index)

    def row(self) -> dict:
        """The draw as table columns (angles in degrees)."""
        return {
            "run": self.index,
            "controller": self.controller,
            "mass_kg": self.mass,
            "k_N_m": self.stiffness,
            "c_Ns_m": self.damping,
            "L0_m": self.length,
            "alpha0_deg": math.degrees(self.swing[0]),
            "beta0_deg": math.degrees(self.swing[1]),
            "wind_e_m_s": self.wind_mean[0],
            "wind_n_m_s": self.wind_mean[1],
            "gust_m_s": self.gust,
        }


def draws(c: Campaign, base: Scenario | None = None) -> list[Draw]:
    """The campaign's runs: grid cells cycled, ranges and directions drawn from the seeded generator;
    the scenario's (c.base(), or base) initial swing, wind and cable length where those axes are None."""
    if c.runs < 1:
        raise ValueError("a campaign needs at least one run")
    if c.swing_deg is not None and (c.alpha_deg is not None or c.beta_deg is not None):
        raise ValueError("--swing draws a magnitude in a random direction: give it or --alpha/--beta, not both")
    base = c.base() if base is None else base
    axes = c.axes(base)
    given = {name: ax for name, ax in axes.items() if ax is not None}
    grid_names = [name for name, ax in given.items() if not ax.is_range]
    cells = list(itertools.product(*(given[name].levels for name in grid_names)))
    rng = np.random.default_rng(c.seed)
    drawn = {
        name: rng.uniform(cast(float, ax.low), cast(float, ax.high), c.runs)
        for name, ax in given.items()
        if ax.is_range
    }
    swing_dir = rng.uniform(0.0, 2.0 * math.pi, c.runs)
    wind_dir = rng.uniform(0.0, 2.0 * math.pi, c.runs)
    own_swing = tuple(base.initial.get("swing", (0.0, 0.0)))
    own_wind = (base.wind.mean, base.wind.gust) if base.wind is not None else ((0.0, 0.0, 0.0), 0.0)
    out = []
    for i in range(c.runs):
        v = dict(zip(grid_names, cells[i % len(cells)]))
        v.update({name: float(values[i]) for name, values in drawn.items()})
        swing = own_swing
        if "swing_deg" in v:
            s = math.radians(float(v["swing_deg"]))
            swing = (s * math.cos(swing_dir[i]) + 0.0, s * math.sin(swing_dir[i]) + 0.0)  # + 0.0: no -0.0
        if "alpha_deg" in v or "beta_deg" in v:
            alpha = math.radians(float(v["alpha_deg"])) if "alpha_deg" in v else own_swing[0]
            swing = (alpha, math.radians(float(v["beta_deg"])) if "beta_deg" in v else own_swing[1])
        wind = own_wind[0]
        if "wind" in v:
            w = float(v["wind"])
            wind = (w * math.cos(wind_dir[i]) + 0.0, w * math.sin(wind_dir[i]) + 0.0, 0.0)
        out.append(
            Draw(
                i,
                str(v["controller"]),
                float(v["mass"]),
                float(v["stiffness"]),
                float(v["damping"]),
                swing,
                wind,
                float(v.get("gust", own_wind[1])),
                float(v.get("length", base.params.L0)),
            )
        )
    return out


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


def fly_batch(
    base: Scenario,
    batch: Sequence[Draw],
    gains: dict | None = None,
    tick: Callable[[int], None] | None = None,
    setup: str = "paper",
) -> list[dict]:
    """Fly draws of one controller together on a plant setup of qspse.simulate.SETUPS; one row
    (draw columns + flattened summary and extras) per draw. tick(vehicle_steps) reports progress."""
    scenarios = [d.scenario(base) for d in batch]
    tr = run_batch(
        base,
        [sc.params for sc in scenarios],
        _initial(scenarios),
        [sc.wind for sc in scenarios],
        [d.controller for d in batch],
        gains,
        setup,
        tick,
        [d.index for d in batch],
    )
    return [{**d.row(), **row} for d, row in zip(batch, metrics.rows(tr))]


def fly_single(base: Scenario, d: Draw, gains: dict | None = None, setup: str = "paper") -> dict:
    """One draw through the single-run path (qspse.simulate.run, metrics.summary and metrics.extras)."""
    tr = run(d.scenario(base), d.controller, gains, setup)
    return {**d.row(), **metrics.flat(metrics.summary(tr)), **metrics.extras(tr)}


def validate(c: Campaign) -> None:
    """ValueError naming what is wrong (case, setup, runs, a law or gain, a law without a batch form), up front."""
    if c.runs < 1:
        raise ValueError(f"--runs must be at least 1 (got {c.runs})")
    base = c.base()
    for name in c.controller.levels:
        batch_controller([make_controller(str(name), base.params.vehicle_model, c.gains)])
    integrator = setup_of(c.setup)[1]
    for d in draws(c, base):
        check_draw(d)
        try:
            stable_substeps(d.scenario(base).params, integrator, base.dt)
        except ValueError as exc:
            raise ValueError(f"run {d.index}: {exc}") from None


def check_draw(d: Draw) -> None:
    """ValueError naming the run and the quantity when a draw is not a physical world (a negative mass,
    a cable of no length or no stiffness, negative damping)."""
    bad = [
        f"{name} {value:g} {unit}"
        for name, value, unit, ok in (
            ("mass", d.mass, "kg", d.mass >= 0.0),
            ("stiffness", d.stiffness, "N/m", d.stiffness > 0.0 or d.mass == 0.0),
            ("damping", d.damping, "N s/m", d.damping >= 0.0),
            ("cable length L0", d.length, "m", d.length > 0.0),
        )
        if not (ok and math.isfinite(value))
    ]
    if bad:
        raise ValueError(f"run {d.index}: {', '.join(bad)} is not a physical load and cable")


def default_batch_size(c: Campaign) -> int:
    """Vehicles per batch when not given: each controller's runs in at least MIN_BATCHES batches, at most
    max_batch; it depends on the campaign only, so every machine and every rerun flies the same batches."""
    runs_per_law = math.ceil(c.runs / max(1, len(c.controller.levels)))
    return max(1, min(max_batch(c.base()), math.ceil(runs_per_law / MIN_BATCHES)))


def plan(c: Campaign, batch_size: int | None = None) -> list[list[Draw]]:
    """The campaign's batches, in a fixed order: per controller (sorted), its draws by run in batches of
    batch_size (default default_batch_size) vehicles; batch i of a plan is always the same draws."""
    size = batch_size or default_batch_size(c)
    if size < 1:
        raise ValueError(f"--batch must be at least 1 (got {size})")
    all_draws = draws(c)
    jobs = []
    for name in sorted({d.controller for d in all_draws}):
        group = [d for d in all_draws if d.controller == name]
        jobs += [group[i : i + size] for i in range(0, len(group), size)]
    return jobs


def fly_job(c: Campaign, batch: Sequence[Draw], tick: Callable[[int], None] | None = None) -> list[dict]:
    """Fly one batch of a plan (draws of one controller); the Campaign travels, not its Scenario (whose
    reference is a closure). The objects alive before it (modules, functions, the worker's own) are frozen out of
    the garbage collector while it flies (gc.freeze: its full collections, each a walk over every one of them, are
    then only over the batch's objects), and given back after."""
    gc.freeze()
    try:
        return fly_batch(c.base(), batch, c.gains, tick, c.setup)
    finally:
        gc.unfreeze()


_counter = None


def _init_worker(counter) -> None:
    """Pool initializer: keep the shared progress counter."""
    global _counter
    _counter = counter


def _tick(n: int) -> None:
    """Add n vehicle-steps to the shared progress counter."""
    assert _counter is not None, "set by the pool initializer"
    with _counter.get_lock():
        _counter.value += n


def _pool_job(args: tuple) -> tuple[int, list[dict]]:
    """A pool task: fly batch `index` of a plan."""
    c, index, batch = args
    return index, fly_job(c, batch, _tick)


def batch_bytes() -> int:
    """Memory a batch's kept columns may take here, bytes: BATCH_BYTES, or less on a machine whose available
    memory (/proc/meminfo) shared by one worker per core would not hold it (a batch peaks at about 1.3x its
    kept columns: MAX_BATCH of 15 s peaks at 3.6 GB)."""
    try:
        with open("/proc/meminfo") as f:
            avail_kb = next(int(line.split()[1]) for line in f if line.startswith("MemAvailable:"))
    except (OSError, StopIteration, ValueError, IndexError):
        return BATCH_BYTES
    per_worker = avail_kb * 1024 * 0.7 / max(1, os.cpu_count() or 1)
    return int(min(BATCH_BYTES, per_worker / 1.3))


def max_batch(sc: Scenario) -> int:
    """Vehicles per batch at most: MAX_BATCH, fewer when their kept columns would pass `batch_bytes()`."""
    per_vehicle = 8 * len(BATCH_COLUMNS) * (round(sc.duration / sc.dt) + 1)
    return max(1, min(MAX_BATCH, batch_bytes() // per_vehicle))


def fly_local(
    c: Campaign, jobs: dict[int, list[Draw]], workers: int | None = None, progress: Progress | None = None
) -> Iterator[tuple[int, list[dict]]]:
    """Fly the batches `jobs` (plan index -> draws) on `workers` spawned processes (default: every core),
    yielding (index, rows) as each batch finishes; progress(vehicle-steps done, in all) about 4 times a second."""
    workers = workers or os.cpu_count() or 1
    if not jobs:
        return
    steps = round(c.base().duration / c.base().dt)
    total = steps * sum(len(b) for b in jobs.values())
    ctx = mp.get_context("spawn")
    counter = ctx.Value("q", 0)
    saved = {k: os.environ.get(k) for k in NUMPY_ENV}
    os.environ.update(NUMPY_ENV)  # inherited by the spawned workers only: numpy reads it on import
    try:
        with ctx.Pool(min(workers, len(jobs)), initializer=_init_worker, initargs=(counter,)) as pool:
            results = pool.imap_unordered(_pool_job, [(c, i, b) for i, b in jobs.items()], chunksize=1)
            left = len(jobs)
            while left:
                try:
                    item = results.next(timeout=0.25)
                except mp.TimeoutError:
                    item = None
                if progress is not None:
                    progress(counter.value, total)
                if item is not None:
                    left -= 1
                    yield item
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    if progress is not None:
        progress(total, total)


def run_campaign(
    c: Campaign, workers: int | None = None, progress: Progress | None = None, batch_size: int | None = None
) -> list[dict]:
    """Fly every draw of c on `workers` processes (default: every core), in memory; rows ordered by run."""
    validate(c)
    jobs = dict(enumerate(plan(c, batch_size)))
    return sorted((row for _, rows in fly_local(c, jobs, workers, progress) for row in rows), key=lambda r: r["run"])


def timed_campaign(
    c: Campaign, workers: int | None = None, progress: Progress | None = None
) -> tuple[list[dict], float]:
    """run_campaign and its wall time, s."""
    t0 = time.perf_counter()
    rows = run_campaign(c, workers, progress)
    return rows, time.perf_counter() - t0


# --- the table ----------------------------------------------------------------------------

#: the figures the Markdown summary and the plots show
KEY_FIGURES = (
    "overshoot_m.x",
    "overshoot_m.y",
    "overshoot_m.z",
    "max_swing_deg.alpha",
    "max_swing_deg.beta",
    "adjusting_time_s.system",
    "hold_error_m",
    "phase_lag_s.x",
    "cable_force_N.estimated",
    "cable_force_N.actual",
)


def markdown_summary(rows: Sequence[dict], c: Campaign, wall_s: float | None = None) -> str:
    """Markdown: the campaign's axes, then per controller the mean, median, p95 and max of each key figure."""
    lines = [f"# Campaign: case {c.case}, {len(rows)} runs, seed {c.seed}, plant {c.setup}, sensors {c.sensors}", ""]
    lines += ["| axis | values |", "|---|---|"] + [
        f"| {k} | {'the scenario' + chr(39) + 's' if v is None else v} |" for k, v in c.axes().items()
    ]
    if wall_s is not None:
        lines += [
            "",
            (
                f"Wall time {wall_s:.1f} s. Adjusting time: last time the kinetic energy exceeds "
                f"{metrics.ENERGY_THRESHOLD_J:g} J (empty: not settled)."
            ),
        ]
    for name in sorted({r["controller"] for r in rows}):
        group = [r for r in rows if r["controller"] == name]
        lines += [
            "",
            f"## {name} ({len(group)} runs)",
            "",
            "| figure | runs | mean | median | p95 | max |",
            "|---|---|---|---|---|---|",
        ]
        for key in KEY_FIGURES:
            v = np.array([r[key] for r in group if r.get(key) is not None], dtype=float)
            v = v[np.isfinite(v)]
            if v.size == 0:
                continue
            lines.append(
                f"| {key} | {v.size} | {v.mean():.4g} | {np.median(v):.4g} | "
                f"{np.percentile(v, 95):.4g} | {v.max():.4g} |"
            )
    return "\n".join(lines) + "\n"
