"""In-process closed loop: a scenario's plant driven by its controller, for one vehicle or a batch.

`closed_loop` is the one loop. Per step it asks its vehicles to record the state, to compute
a command from their measurements and to apply it; `Single` (one `Plant`, one controller:
`qspse case`, `qspse paper`) and `Batch` (a `BatchPlant` of N vehicles with the batched form
of their controllers: `qspse campaign`) do that, each as tightly as its plant allows. Both
record the raw state only and derive the columns (angles, swing, cable, energies) after the
run, or chunk by chunk, with the same numpy functions (`derive`), so a batch's figures are the
single run's.

Two plant setups: "paper" (the paper's: Euler attitude model, forward Euler at the scenario
step, torques applied directly) and "rigid" (quaternion rigid body with motor lag,
semi-implicit Euler, the command turned into four clamped rotor speeds by the allocation).

The measurement is built from the plant's outputs (position, velocity, Euler angles, body
rates, swing angles); the controller never sees the swing rates, the load mass or the cable
tension.
"""

from __future__ import annotations

from array import array
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from struct import Struct
from typing import Protocol, TypeVar, cast

import numpy as np

from autopilot.control import Controller, Measurement, make_controller
from autopilot.control.base import Command, Reference
from autopilot.control.batch import BatchLaw, batch_controller
from common.allocation import rotors_from_wrench
from common.sensors import SensorErrors
from qspse.scenarios import Scenario
from sitl.physics import Plant, PlantParams, Wind
from sitl.physics import batch as bp

SETUPS = {"paper": ("euler", "euler"), "rigid": ("rigid", "semi-implicit")}  #: setup -> (model, integrator)

#: recorded columns, in order (world ENU, rad, m, N, J)
COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "x_ref",
    "y_ref",
    "z_ref",
    "phi",
    "theta",
    "psi",
    "alpha",
    "beta",
    "cable_length",
    "tension",
    "force_est",
    "length_est",
    "ke_quad",
    "ke_load",
    "ke_total",
    "thrust",
)
#: the columns a batch keeps per vehicle at every row: those the figures of qspse.metrics read over time
BATCH_COLUMNS = (
    "x",
    "y",
    "z",
    "alpha",
    "beta",
    "tension",
    "ke_quad",
    "ke_load",
    "ke_total",
)
#: the columns a batch keeps at the row of the scenario's estimate time only: the figures read them there
#: (metrics.value_at), so a batch's memory is the nine columns above
BATCH_SAMPLED = ("cable_length", "force_est", "length_est")
#: rows a batch derives its columns from at once, at most, and the steps of noise its sensors draw at once
CHUNK_STEPS = 250
#: values per recorded row and vehicle a batch's chunk holds at most (its rows times vehicles)
CHUNK_VALUES = 50_000
#: first word of every measurement-noise seed (the second is the run's sensor_seed)
SENSOR_SEED = 0x5E4502


class MeasurementErrors:
    """The delays and seeded white noise of SensorErrors on N vehicles' measurements, as rows (14, N): position
    (3), velocity (3), Euler angles (3), body rates (3), swing (2). Vehicle v draws its noise from its own
    generator, seeded (SENSOR_SEED, seeds[v]), in order, so a vehicle measures the same
    alone (qspse case) or in a batch (qspse campaign). Before a delay has passed, the first measurement holds."""

    def __init__(self, errors: SensorErrors, seeds: Sequence[int], dt: float) -> None:
        e = errors
        self.sigma = np.array(
            [e.pos_noise] * 3 + [e.vel_noise] * 3 + [e.att_noise] * 3 + [e.rate_noise] * 3 + [e.swing_noise] * 2
        )[:, None]
        steps = [round(d / dt) for d in (e.pos_delay, e.att_delay, e.swing_delay)]
        self.groups = ((0, 6, steps[0]), (6, 12, steps[1]), (12, 14, steps[2]))
        self.depth = max(steps) + 1
        self.n = len(seeds)
        self.ring = np.zeros((self.depth, 14, self.n))
        self.rngs = [np.random.default_rng([SENSOR_SEED, int(s)]) for s in seeds]
        #: steps drawn at once (a vehicle's stream of draws is the same whatever the chunk: standard_normal fills
        #: in order; fewer steps cost more calls, 28 KB a vehicle at 250)
        self.chunk = CHUNK_STEPS
        self._raw = np.empty((self.n, self.chunk, 14))  # each vehicle's draws contiguous, as it draws them alone
        self.k, self.i = 0, self.chunk

    def __call__(self, true: np.ndarray) -> np.ndarray:
        """The measured rows (14, N) for this step's true rows (14, N)."""
        self.ring[self.k % self.depth] = true
        return self._measured()

    def of_parts(self, *parts: np.ndarray) -> np.ndarray:
        """As __call__ of the true rows stacked from parts (rows, N) (position, velocity, Euler angles,
        body rates, swing: 14 rows in all), written straight into the delay line."""
        np.concatenate(parts, out=self.ring[self.k % self.depth])
        return self._measured()

    def _measured(self) -> np.ndarray:
        """This step's noise (draw times sigma) plus each group's delayed true rows; the step counted."""
        k, ring, depth = self.k, self.ring, self.depth
        if self.i == self.chunk:
            raw = self._raw
            for v, rng in enumerate(self.rngs):
                rng.standard_normal(out=raw[v])  # the draws of standard_normal((chunk, 14))
            self.i = 0
        out = np.multiply(self._raw[:, self.i].T, self.sigma)
        for lo, hi, d in self.groups:  # position and velocity, attitude and rates, swing
            np.add(out[lo:hi], ring[max(k - d, 0) % depth, lo:hi], out=out[lo:hi])
        self.k, self.i = k + 1, self.i + 1
        return out


@dataclass
class Trace:
    """The recorded run: one row per step, columns named in COLUMNS."""

    scenario: Scenario
    controller: str
    data: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        """One column by name, shape (rows,)."""
        return self.data[:, COLUMNS.index(name)]

    @property
    def has_load(self) -> bool:
        """True when a load hangs on the cable."""
        return self.scenario.params.has_load


class SampledRows:
    """A column kept at a few rows only (rows, N) as far as indexing by an int row goes; any other use fails."""

    def __init__(self, rows: int, n: int, kept: Sequence[int]) -> None:
        self.shape = (rows, n)
        self.rows = {int(r) % rows: np.full(n, np.nan) for r in kept}

    def __getitem__(self, row: int) -> np.ndarray:
        """The values (N,) of a kept row; IndexError for another one."""
        if not isinstance(row, (int, np.integer)) or int(row) % self.shape[0] not in self.rows:
            raise IndexError(f"a batch keeps this column at rows {sorted(self.rows)} only, not {row!r}")
        return self.rows[int(row) % self.shape[0]]


@dataclass
class BatchTrace:
    """The recorded runs of a batch of N vehicles flying one scenario's task: columns of shape
    (rows, N) per vehicle (BATCH_COLUMNS; BATCH_SAMPLED as SampledRows),
    (rows,) for "t" and (rows, 1) for the reference."""

    scenario: Scenario
    controller: str
    columns: dict[str, np.ndarray]  #: SampledRows stand for the (rows, N) columns of BATCH_SAMPLED
    has_load: np.ndarray  #: (N,) bool

    def __getitem__(self, name: str) -> np.ndarray:
        """One column by name."""
        return self.columns[name]


def setup_of(setup: str) -> tuple[str, str]:
    """(attitude model, integrator) of a plant setup; ValueError for an unknown one."""
    if setup not in SETUPS:
        raise ValueError(f"unknown plant setup {setup!r}; known: {', '.join(SETUPS)}")
    return SETUPS[setup]


CommandT = TypeVar("CommandT")


class Vehicles(Protocol[CommandT]):
    """One vehicle or a batch in the closed loop, with its kind of command."""

    def record(self, ref: Reference) -> None:
        """Keep this step's state, reference point and controller estimates."""

    def command(self, t: float, ref: Reference) -> CommandT:
        """The controllers' command for the measurements now, at time t (s)."""

    def actuate(self, command: CommandT) -> None:
        """Apply a command for one step."""


def closed_loop(vehicles: Vehicles[CommandT], reference: Callable[[float], Reference], steps: int, dt: float) -> None:
    """Fly `steps` steps of dt seconds tracking reference(t); the state is recorded before each
    step and once after the last (steps + 1 rows)."""
    record, command, actuate = vehicles.record, vehicles.command, vehicles.actuate
    for i in range(steps):
        t = i * dt
        ref = reference(t)
        record(ref)
        actuate(command(t, ref))
    record(reference(steps * dt))


def make_plant(sc: Scenario, setup: str = "paper") -> Plant:
    """The plant of a scenario in one of SETUPS, reset to the scenario's initial state."""
    model, integrator = setup_of(setup)
    plant = Plant(
        params=sc.params, model=model, integrator=integrator, dt=sc.dt, ground=False, wind=sc.wind, pulses=sc.pulses
    )
    plant.reset(**sc.initial)
    return plant


class Single:
    """One Plant and one controller in the closed loop; records packed rows (no Python object per
    step for the garbage collector to walk)."""

    def __init__(
        self, plant: Plant, ctrl: Controller, setup: str, dt: float, errors: MeasurementErrors | None = None
    ) -> None:
        self.plant, self.ctrl = plant, ctrl
        self.rows: list[bytes] = []
        self.estimates: list[dict[str, float]] = []
        self.thrusts = array("d")
        pack, rows, ests, estimates = Struct(f"{len(plant.y) + 3}d").pack, self.rows, self.estimates, ctrl.estimates
        update, sensors, thrusts = ctrl.update, plant.sensors, self.thrusts
        if setup == "paper":
            step = plant.step_wrench
        else:
            step_rotors, airframe = plant.step_rotors, plant.params.airframe

            def step(thrust: float, torque: tuple[float, float, float]) -> None:
                step_rotors(rotors_from_wrench(airframe, thrust, torque))

        def record(ref: Reference) -> None:
            rows.append(pack(*plant.y, *ref.pos))
            ests.append(estimates())

        def command(t: float, ref: Reference) -> Command:
            return update(Measurement(t, *sensors()), ref, dt)

        if errors is not None:

            def measured_command(t: float, ref: Reference) -> Command:
                pos, vel, euler, rates, swing = sensors()
                m = errors(np.array([*pos, *vel, *euler, *rates, *(swing or (0.0, 0.0))])[:, None])[:, 0].tolist()
                measured = Measurement(
                    t,
                    tuple(m[0:3]),
                    tuple(m[3:6]),
                    tuple(m[6:9]),
                    tuple(m[9:12]),
                    None if swing is None else tuple(m[12:14]),
                )
                return update(measured, ref, dt)

        def actuate(cmd: Command) -> None:
            thrusts.append(cmd.thrust)
            step(cmd.thrust, cmd.torque)

        self.record, self.actuate = record, actuate
        self.command = command if errors is None else measured_command

    def trace(self, sc: Scenario, name: str) -> Trace:
        """The Trace of the recorded rows (the thrust of the last row, after the last step, is NaN)."""
        table = np.frombuffer(b"".join(self.rows)).reshape(len(self.rows), -1).T
        y, refs = table[:-3], table[-3:]
        d = derive(bp.BatchParams([self.plant.params]), self.plant.model, y)
        d["force_est"] = np.array([e.get("cable_force", np.nan) for e in self.estimates], dtype=np.float64)
        d["length_est"] = np.array([e.get("cable_length", np.nan) for e in self.estimates], dtype=np.float64)
        d["t"] = np.arange(y.shape[1]) * sc.dt
        d.update(zip(("x_ref", "y_ref", "z_ref"), refs))
        d["thrust"] = np.array([*self.thrusts, np.nan], dtype=np.float64)
        return Trace(sc, name, np.column_stack([np.asarray(d[c], dtype=float) for c in COLUMNS]))


def run(
    sc: Scenario, controller: str | Controller = "nftsmc", gains: dict[str, float] | None = None, setup: str = "paper"
) -> Trace:
    """Fly scenario sc with a controller (a name or an instance) on a plant setup; record every step."""
    ctrl = make_controller(controller, sc.params.vehicle_model, gains) if isinstance(controller, str) else controller
    ctrl.reset()
    errors = None if sc.sensors.ideal else MeasurementErrors(sc.sensors, [sc.sensor_seed], sc.dt)
    vehicle = Single(make_plant(sc, setup), ctrl, setup, sc.dt, errors)
    closed_loop(vehicle, sc.reference, int(round(sc.duration / sc.dt)), sc.dt)
    return vehicle.trace(sc, controller if isinstance(controller, str) else ctrl.name)


class Batch:
    """N plants (one BatchPlant) and the batched form of their N controllers of one law in the closed
    loop; derives BATCH_COLUMNS every chunk of rows, so only those columns are kept."""

    def __init__(
        self,
        plant: bp.BatchPlant,
        ctrl: BatchLaw,
        setup: str,
        dt: float,
        steps: int,
        tick: Callable[[int], None] | None = None,
        errors: MeasurementErrors | None = None,
        sampled_rows: Sequence[int] = (),
    ) -> None:
        self.plant, self.ctrl, self.steps, self.tick = plant, ctrl, steps, tick
        n, rows = plant.n, steps + 1
        self.columns = {c: np.empty((rows, n)) for c in BATCH_COLUMNS}
        #: BATCH_SAMPLED at rows sampled_rows only
        self.sampled = {c: SampledRows(rows, n, sampled_rows) for c in BATCH_SAMPLED}
        self.refs = np.empty((rows, 3))
        #: rows a chunk holds: CHUNK_STEPS, fewer for a large batch so the chunk's arrays stay in cache
        self.chunk = chunk = max(8, min(CHUNK_STEPS, CHUNK_VALUES // max(1, n)))
        self._y = np.zeros((plant.y.shape[0], chunk, n))
        #: the state rows the chunk's derivation reads (positions, both velocities; body rates of the rigid model):
        #: the others are neither copied nor read (the swing, cable and Euler-form rates come from the plant)
        self._rows = (slice(0, 6), slice(9, 12)) + ((slice(16, 19),) if plant.model == "rigid" else ())
        self._rates = np.empty((3, chunk, n))  # the plant's own evaluations of the recorded states
        self._swing = np.empty((2, chunk, n))
        self._length_rate = np.empty((2, chunk, n))
        self._est = np.empty((chunk, 2, n))
        self.row = self._k = 0  # rows recorded; rows in the chunk
        has_load, p = plant.p.has_load, plant.p
        update = ctrl.update
        if setup == "paper":
            step = plant.step_wrench
        else:

            def step(thrust: np.ndarray, torque: np.ndarray) -> None:
                plant.step_rotors(bp.rotors_from_wrench(p, thrust, torque))

        def command(t: float, ref: Reference) -> tuple[np.ndarray, np.ndarray]:
            euler = plant.euler
            return update(
                plant.pos,
                plant.vel,
                euler,
                bp.euler_rates_from_body_rates(euler, plant.body_rates),
                plant.swing,
                has_load,
                ref,
                dt,
            )

        if errors is not None:

            def measured_command(t: float, ref: Reference) -> tuple[np.ndarray, np.ndarray]:
                m = errors.of_parts(plant.pos, plant.vel, plant.euler, plant.body_rates, plant.swing)
                euler = m[6:9]
                return update(
                    m[0:3], m[3:6], euler, bp.euler_rates_from_body_rates(euler, m[9:12]), m[12:14], has_load, ref, dt
                )

        def actuate(cmd: tuple[np.ndarray, np.ndarray]) -> None:
            step(*cmd)

        self.command = command if errors is None else measured_command
        self.actuate = actuate

    def record(self, ref: Reference) -> None:
        """Keep the state and estimates of this row; derive the chunk's columns when it is full or last."""
        k, plant = self._k, self.plant
        y, kept = plant.y, self._y
        for rows in self._rows:
            kept[rows, k] = y[rows]
        self._rates[:, k] = plant.body_rates  # evaluated here once, for the sensors of this step too
        self._swing[:, k] = plant.swing
        length, _, ldot = plant.geometry()
        self._length_rate[0, k], self._length_rate[1, k] = length, ldot
        est = self.ctrl.estimates()
        self._est[k, 0], self._est[k, 1] = est["cable_force"], est["cable_length"]
        self.refs[self.row] = ref.pos
        self.row, self._k = self.row + 1, k + 1
        if self._k == self.chunk or self.row == self.steps + 1:
            self._flush()

    def _flush(self) -> None:
        """Derive the chunk's columns into the kept ones and report the steps done."""
        k, end = self._k, self.row
        d = derive(
            self.plant.p,
            self.plant.model,
            self._y[:, :k],
            self._rates[:, :k],
            self._swing[:, :k],
            (self._length_rate[0, :k], self._length_rate[1, :k]),
            angles=False,
        )
        d["force_est"], d["length_est"] = self._est[:k, 0], self._est[:k, 1]
        for name, column in self.columns.items():
            column[end - k : end] = d[name]
        for name, sampled in self.sampled.items():
            for row, values in sampled.rows.items():
                if end - k <= row < end:
                    values[:] = d[name][row - (end - k)]
        self._k = 0
        if self.tick is not None:
            self.tick(k * self.plant.n if end <= self.steps else (k - 1) * self.plant.n)

    def trace(self, sc: Scenario, name: str) -> BatchTrace:
        """The BatchTrace of the recorded rows."""
        # a SampledRows indexes by row as the (rows, N) column it stands for, which is all the figures do
        cols: dict[str, np.ndarray] = {**self.columns, **cast(dict[str, np.ndarray], self.sampled)}
        cols["t"] = np.arange(self.steps + 1) * sc.dt
        cols.update((c, self.refs[:, i : i + 1]) for i, c in enumerate(("x_ref", "y_ref", "z_ref")))
        return BatchTrace(sc, name, cols, self.plant.p.has_load)


def run_batch(
    sc: Scenario,
    params: Sequence[PlantParams],
    initial: dict,
    winds: Sequence[Wind | None],
    controllers: Sequence[str],
    gains: dict[str, float] | None = None,
    setup: str = "paper",
    tick: Callable[[int], None] | None = None,
    sensor_seeds: Sequence[int] | None = None,
) -> BatchTrace:
    """Fly N vehicles on sc's task (reference, duration, step, pulses) together, vehicle v with
    params[v], winds[v] and controllers[v] (one law for all); initial: BatchPlant.reset arguments,
    one value for all or one per vehicle (last axis N); sc.sensors' errors seeded by sensor_seeds[v]
    (default: sc.sensor_seed for all). tick(vehicle_steps) reports progress."""
    model, integrator = setup_of(setup)
    ctrl = batch_controller([make_controller(c, p.vehicle_model, gains) for c, p in zip(controllers, params)])
    plant = bp.BatchPlant(params, model=model, integrator=integrator, dt=sc.dt, winds=winds, pulses=sc.pulses)
    plant.reset(**initial)
    steps = int(round(sc.duration / sc.dt))
    seeds = [sc.sensor_seed] * len(params) if sensor_seeds is None else list(sensor_seeds)
    errors = None if sc.sensors.ideal else MeasurementErrors(sc.sensors, seeds, sc.dt)
    at_estimate = int(np.argmin(np.abs(np.arange(steps + 1) * sc.dt - sc.estimate_time)))  # as metrics.value_at
    vehicles = Batch(plant, ctrl, setup, sc.dt, steps, tick, errors, (at_estimate,))
    closed_loop(vehicles, sc.reference, steps, sc.dt)
    return vehicles.trace(sc, ctrl.name)


def derive(
    p: bp.BatchParams,
    model: str,
    y: np.ndarray,
    rates: np.ndarray | None = None,
    swing: np.ndarray | None = None,
    length_rate: tuple[np.ndarray, np.ndarray] | None = None,
    angles: bool = True,
) -> dict[str, np.ndarray]:
    """The derived columns of recorded states y (state rows, then any time and vehicle axes) of
    plants with parameters p (broadcast over the last axis): position (m), Euler angles and
    swing (rad; swing 0 without a load), cable length (m) and tension (N), kinetic energies (J).

    rates (body FLU, rad/s), swing (rad) and length_rate (cable length m, its rate m/s), where given,
    are those the plant evaluated for the same states (BatchPlant.body_rates, .swing, .geometry): the
    same numbers, not evaluated again. angles False: no Euler angle columns."""
    euler = None
    if model == "euler":
        euler = y[12:15]
        rates = bp.body_rates_from_euler_rates(y[12:15], y[15:18]) if rates is None else rates
    else:
        euler, rates = (bp.euler_from_quaternion(y[12:16]) if angles else None), y[16:19]
    if length_rate is None or swing is None:
        length, n, ldot = bp.cable_geometry(y)
        swing = bp.swing_of(n) if swing is None else swing
    length, ldot = (length, ldot) if length_rate is None else length_rate
    swing = np.where(p.has_load, swing, 0.0)
    ke = bp.kinetic_energy(p, y, rates)
    out = {} if euler is None or not angles else {"phi": euler[0], "theta": euler[1], "psi": euler[2]}
    return {
        **out,
        "x": y[0],
        "y": y[1],
        "z": y[2],
        "alpha": swing[0],
        "beta": swing[1],
        "cable_length": length,
        "tension": bp.cable_tension(p, length, ldot),
        "ke_quad": ke[0],
        "ke_load": ke[1],
        "ke_total": ke[2],
    }
