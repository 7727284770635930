"""N plants stepped together: the equations and the initial state of `dynamics.py`, the steps of
`integrators.py`, the mixer (`common.allocation`) and the frame conversions (`common.frames`) run
over numpy arrays (their array forms, `common.numeric.array_form`: one source for both), so each
vehicle matches a `Plant` operation for operation.

Scope: both attitude models ("euler", the paper's Eq. 15, and "rigid", quaternion with motor
lag), torques applied directly (`step_wrench`) or rotor speeds (`step_rotors`), no ground,
integrators "euler" and "semi-implicit". Each vehicle has its
own `PlantParams` and wind; pulses are shared. State is an array of shape (22 or 23, N) in the
layout of `dynamics.py` (rows 0-2 position, 3-5 velocity, 6-8 load position, 9-11 load
velocity, then the model's attitude rows, then four rotor speeds); world ENU, SI units.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from common.numeric import array_form
from sitl.physics import integrators
from sitl.physics.disturbances import ForcePulse, Pulse, SwingPulse, Wind
from sitl.physics.dynamics import ATT, ATT_SIZE
from sitl.physics.params import PlantParams

Array = NDArray[np.float64]
Geometry = tuple[Array, Array, Array]  #: cable length (N,) m, unit vectors (3, N), length rate (N,) m/s

BATCH_INTEGRATORS = ("euler", "semi-implicit")
_dyn = array_form("sitl.physics.dynamics")  #: the equations of motion over arrays
_int = array_form("sitl.physics.integrators")
_dist = array_form("sitl.physics.disturbances")
_frames = array_form("common.frames")
_mixer = array_form("common.allocation")


class BatchParams:
    """PlantParams of N vehicles as arrays of shape (N,), one attribute per field (units as PlantParams)."""

    M: Array
    m: Array
    L0: Array
    k: Array
    c: Array
    g: Array
    Ixx: Array
    Iyy: Array
    Izz: Array
    J_rp: Array
    c_T: Array
    c_M: Array
    d: Array
    w_max: Array
    tau_motor: Array
    K0: Array
    K1: Array
    K2: Array
    quad_K1: Array
    quad_K2: Array
    gear_height: Array
    friction: Array
    contact_radius: Array

    def __init__(self, params: Sequence[PlantParams]) -> None:
        for f in fields(PlantParams):
            setattr(self, f.name, np.array([getattr(p, f.name) for p in params], dtype=np.float64))
        self.has_load: NDArray[np.bool_] = self.m > 0.0  #: as PlantParams.has_load

    @property
    def static_length(self) -> Array:
        """Cable lengths with the loads hanging at rest, L0 + m g / k, m (as PlantParams.static_length)."""
        return self.L0 + self.m * self.g / self.k

    @property
    def hover_speed(self) -> Array:
        """Rotor speeds that carry quadrotor and load, sqrt((M + m) g / (4 c_T)), rad/s (as PlantParams)."""
        return np.sqrt((self.M + self.m) * self.g / (4.0 * self.c_T))


# --- the conversions and the mixer of common/ over vehicles (their array forms) ---------------


def thrust_direction(euler: Array) -> Array:
    """Body z axis in world ENU, shape (3, ...), of Z-Y-X Euler angles (rad) of shape (3, ...) (frames)."""
    return np.array(_frames.thrust_direction(euler[0], euler[1], euler[2]))


def body_rates_from_euler_rates(euler: Array, rates: Array) -> Array:
    """Body FLU rates (p, q, r), rad/s, shape (3, ...), from Z-Y-X Euler angles (rad) and their
    derivatives (rad/s), each shape (3, ...) (frames.body_rates_from_euler_rates)."""
    return np.array(_frames.body_rates_from_euler_rates(euler, rates))


def euler_rates_from_body_rates(euler: Array, rates: Array) -> Array:
    """Z-Y-X Euler angle derivatives, rad/s, shape (3, ...), from Euler angles (rad) and body FLU
    rates (p, q, r) rad/s, each shape (3, ...) (frames.euler_rates_from_body_rates)."""
    return np.array(_frames.euler_rates_from_body_rates(euler, rates))


def quaternion_from_euler(euler: Array) -> Array:
    """Unit quaternions (w, x, y, z), body to world, shape (4, ...), of Z-Y-X Euler angles (rad) of
    shape (3, ...) (frames.quaternion_from_euler)."""
    return np.array(_frames.quaternion_from_euler(euler[0], euler[1], euler[2]))


def euler_from_quaternion(q: Array) -> Array:
    """Z-Y-X Euler angles, rad, shape (3, ...), of unit quaternions (w, x, y, z) of shape (4, ...)
    (frames.euler_from_quaternion)."""
    return np.array(_frames.euler_from_quaternion(q[0], q[1], q[2], q[3]))


def rotors_from_wrench(p: BatchParams, thrust: Array, torque: Array) -> Array:
    """Rotor speeds, shape (4, N), rad/s clamped to [0, w_max], PX4 quad-X order, for thrusts (N,)
    in N along body z and body FLU torques (3, N) in N m (allocation.rotors_from_wrench)."""
    return np.array(_mixer.rotors_from_wrench(p, thrust, torque))


def wrench_from_rotors(p: BatchParams, w: Array) -> tuple[Array, Array]:
    """Collective thrusts (N,) in N and body FLU torques (3, N) in N m of rotor speeds (4, N) rad/s
    (allocation.wrench_from_rotors)."""
    thrust, torque = _mixer.wrench_from_rotors(p, w)
    return thrust, np.array(torque)


class BatchWind:
    """Winds of N vehicles (`Wind` each, or None for still air) evaluated together, world ENU m/s."""

    def __init__(self, winds: Sequence[Wind | None]) -> None:
        each = [Wind() if w is None else w for w in winds]
        self.mean: Array = np.array([w.mean for w in each], dtype=np.float64).T  # (3, N)
        self.gust: Array = np.array([w.gust for w in each], dtype=np.float64)
        self.gusty = bool(np.any(self.gust != 0.0))
        #: gust phases, rad, shape (3 axes, 3 components, N)
        self.phases: Array = np.array([w._phases for w in each], dtype=np.float64).transpose(1, 2, 0)
        self.calm = not self.gusty and not np.any(self.mean != 0.0)

    def at(self, t: float) -> Array:
        """Wind velocity of every vehicle at time t (s), shape (3, N), as Wind.at."""
        if not self.gusty:
            return self.mean
        ph, scale = self.phases, self.gust / _dist.GUST_SCALE
        gusty = np.array([_dist.gust_axis(self.mean[i], scale, ph[i, 0], ph[i, 1], ph[i, 2], t) for i in range(3)])
        return np.where(self.gust == 0.0, self.mean, gusty)


class BatchPlant:
    """N quadrotor-cable-load plants (one attitude model, no ground) stepped at one rate."""

    def __init__(
        self,
        params: Sequence[PlantParams],
        model: str = "euler",
        integrator: str = "euler",
        dt: float = 0.001,
        winds: Sequence[Wind | None] | None = None,
        pulses: Sequence[Pulse] = (),
    ) -> None:
        if model not in ATT_SIZE:
            raise ValueError(f"unknown attitude model {model!r}; choose 'euler' or 'rigid'")
        if integrator not in BATCH_INTEGRATORS:
            raise ValueError(f"batch integrator {integrator!r} not supported; choose {', '.join(BATCH_INTEGRATORS)}")
        self.n = len(params)
        self.p = BatchParams(params)
        self.model = model
        self._euler_model = model == "euler"
        self.r = ATT + ATT_SIZE[model]  #: first rotor row
        self.dt = dt
        self.integrator = integrator
        #: substeps per step of each vehicle, as its Plant takes them (ValueError naming the limit when unstable)
        self.substeps = np.array([integrators.stable_substeps(p, integrator, dt) for p in params], dtype=np.int64)
        self._most_substeps = int(self.substeps.max()) if self.n else 1
        self._no_force: Array = np.zeros((3, self.n))  #: the extra load force where no pulse acts (read only)
        self._no_force.flags.writeable = False
        self.wind = BatchWind(winds if winds is not None else [None] * self.n)
        self.pulses = tuple(pulses)
        self.t = 0.0
        self.y: Array = np.zeros((self.r + 4, self.n))
        self._geo: Geometry | None = None
        # body rates and swing of the state they were computed from (kept by identity: the state array is
        # replaced each step, never written in place), so the recorder and the sensors share one evaluation
        self._rates_of: tuple[Array, Array] | None = None
        self._swing_of: tuple[Geometry, Array] | None = None
        # the held wrench (N, N m), or the rotor commands (rad/s) the lagged rotors follow (rigid)
        self._thrust: Array = np.zeros(self.n)
        self._torque: Array = np.zeros((3, self.n))
        self._cmd: Array | None = None
        self.reset()

    # --- initial state ------------------------------------------------------------------

    def reset(
        self,
        pos: ArrayLike = (0.0, 0.0, 0.0),
        vel: ArrayLike = (0.0, 0.0, 0.0),
        euler: ArrayLike = (0.0, 0.0, 0.0),
        rates: ArrayLike = (0.0, 0.0, 0.0),
        swing: ArrayLike = (0.0, 0.0),
        swing_rates: ArrayLike = (0.0, 0.0),
        cable_length: ArrayLike | None = None,
        cable_rate: ArrayLike = 0.0,
        rotor_speeds: ArrayLike | None = None,
        t: float = 0.0,
    ) -> None:
        """Set every state as Plant.reset does (dynamics.initial_state); each argument a value for all
        or one per vehicle (last axis N): world ENU m, m/s, rad, body FLU rad/s, rotors rad/s."""
        p, n = self.p, self.n

        def rows(v: ArrayLike, count: int) -> Array:
            return np.broadcast_to(np.asarray(v, dtype=np.float64).reshape(count, -1), (count, n))

        length = p.static_length if cable_length is None else rows(cable_length, 1)[0]
        rotors = np.broadcast_to(p.hover_speed, (4, n)) if rotor_speeds is None else rows(rotor_speeds, 4)
        state = _dyn.initial_state(
            self._euler_model,
            rows(pos, 3),
            rows(vel, 3),
            rows(euler, 3),
            rows(rates, 3),
            rows(swing, 2),
            rows(swing_rates, 2),
            length,
            rows(cable_rate, 1)[0],
            rotors,
        )
        self.y = np.array([np.broadcast_to(row, (n,)) for row in state])
        self.t, self._geo = t, None

    # --- equations of motion ------------------------------------------------------------

    def geometry(self) -> Geometry:
        """Cable length L (m), unit vectors n (3, N) from load to quadrotor, L_dot (m/s) of the current state."""
        if self._geo is None:
            self._geo = cable_geometry(self.y)
        return self._geo

    def _deriv(self, y: Array, geo: Geometry, tension: Array | float | None, t: Array | float | None = None) -> Array:
        """State derivative with the held wrench or the lagged rotors at time t (s; one per vehicle within
        substeps; None: now); tension None: from the state."""
        p, cmd = self.p, self._cmd
        t = self.t if t is None else t
        length, n, ldot = geo
        T = cable_tension(p, length, ldot) if tension is None else tension
        if cmd is None:
            thrust, torque = self._thrust, self._torque
        else:
            thrust, torque = wrench_from_rotors(p, y[self.r : self.r + 4])
        w = self.wind.at(t)  # type: ignore[arg-type]  # one time for all, or one per vehicle (gust_axis broadcasts)
        extra: Array | float = 0.0
        pushed = False
        for pulse in self.pulses:
            f = _pulse_force(pulse, t, n, length, p.m)
            if f is not None:
                extra, pushed = extra + f, True
        ex = np.zeros((3, self.n)) + extra if pushed else self._no_force  # no pulse acts: the zeros as they were
        return np.array(
            _dyn.state_derivative(
                p,
                self._euler_model,
                y,
                thrust,
                torque[0],
                torque[1],
                torque[2],
                T,
                n[0],
                n[1],
                n[2],
                w[0],
                w[1],
                w[2],
                ex[0],
                ex[1],
                ex[2],
                cmd is not None,
                cmd,
            )
        )

    def derivative(self) -> Array:
        """Time derivative (rows, N) of the current state with the held inputs (as Dynamics.deriv)."""
        return self._deriv(self.y, self.geometry(), None)

    # --- stepping -----------------------------------------------------------------------

    def step_wrench(self, thrust: Array, torque: Array) -> None:
        """Advance dt seconds with collective thrusts (N,) in N and body torques (3, N) in N m."""
        self._cmd, self._thrust, self._torque = None, thrust, torque
        self.y[self.r :] = rotors_from_wrench(self.p, thrust, torque)
        self._advance()

    def step_rotors(self, speeds: Array) -> None:
        """Advance dt seconds with rotor speed commands (4, N), rad/s clamped to [0, w_max] (as Plant.step_rotors)."""
        cmd = np.clip(speeds, 0.0, self.p.w_max)
        if self.model == "rigid":
            self._cmd = cmd
        else:  # the Euler form has no motor dynamics: speeds act at once
            self._cmd = None
            self.y[self.r :] = cmd
            self._thrust, self._torque = wrench_from_rotors(self.p, cmd)
        self._advance()

    def _advance(self) -> None:
        """One integrator step of dt (integrators.py's updates), then the quaternion renormalised
        (rigid), as Plant._advance."""
        y, h, geo = self.y, self.dt, self.geometry()
        subs = self.substeps
        if self.integrator == "euler" and self._most_substeps > 1:  # as Plant._advance's substeps, per vehicle
            hv, tv = self.dt / subs, np.full(self.n, self.t)
            for j in range(self._most_substeps):
                stepped = _int.euler_update(y, self._deriv(y, cable_geometry(y), None, tv), hv)
                y, tv = np.where(j < subs, stepped, y), tv + hv
        elif self.integrator == "euler":
            y = _int.euler_update(y, self._deriv(y, geo, None), h)
        else:  # semi-implicit, as integrators.semi_implicit_step
            k = self._deriv(y, geo, 0.0)  # every force but the cable's
            att = 15 if self._euler_model else 16  # the attitude's accelerations (Dynamics.accelerations_at)
            a = (k[3], k[4], k[5], k[9], k[10], k[11], k[att], k[att + 1], k[att + 2])
            length, n, ldot = geo
            T = _int.implicit_tension(self.p, h, length, n[0], n[1], n[2], ldot, a)
            cmd = self._cmd
            y = np.array(
                _int.semi_implicit_update(self.p, self._euler_model, y, a, h, T, n[0], n[1], n[2], cmd is not None, cmd)
            )
        if not self._euler_model:
            y[12:16] = _int.unit_quaternion(y[12], y[13], y[14], y[15])
        geo = cable_geometry(y)
        touch = self.p.has_load & (geo[0] < self.p.contact_radius)
        if touch.any():  # as Plant._load_contact, for the vehicles whose load touches them
            y[0:12] = np.where(touch, np.array(_dyn.load_contact(self.p, y, False)), y[0:12])
            geo = cable_geometry(y)
        self.y, self.t, self._geo = y, self.t + self.dt, geo

    # --- outputs ------------------------------------------------------------------------

    @property
    def pos(self) -> Array:
        """Quadrotor positions, world ENU, m, shape (3, N)."""
        return self.y[0:3]

    @property
    def vel(self) -> Array:
        """Quadrotor velocities, world ENU, m/s, shape (3, N)."""
        return self.y[3:6]

    @property
    def euler(self) -> Array:
        """Z-Y-X Euler angles (phi, theta, psi), rad, shape (3, N)."""
        return self.y[12:15] if self._euler_model else euler_from_quaternion(self.y[12:16])

    @property
    def body_rates(self) -> Array:
        """Body FLU rates (p, q, r), rad/s, shape (3, N) (evaluated once per state)."""
        if not self._euler_model:
            return self.y[16:19]
        if self._rates_of is None or self._rates_of[0] is not self.y:
            self._rates_of = (self.y, body_rates_from_euler_rates(self.y[12:15], self.y[15:18]))
        return self._rates_of[1]

    @property
    def rotor_speeds(self) -> Array:
        """Rotor speeds in PX4 quad-X order, rad/s, shape (4, N)."""
        return self.y[self.r :]

    @property
    def swing(self) -> Array:
        """Swing angles (alpha, beta), rad, shape (2, N) (meaningless where there is no load; evaluated once
        per state)."""
        geo = self.geometry()
        if self._swing_of is None or self._swing_of[0] is not geo:
            self._swing_of = (geo, swing_of(geo[1]))
        return self._swing_of[1]

    @property
    def cable_length(self) -> Array:
        """Distances between quadrotors and loads, m, shape (N,)."""
        return self.geometry()[0]

    @property
    def tension(self) -> Array:
        """Cable tensions, N, shape (N,)."""
        length, _, ldot = self.geometry()
        return cable_tension(self.p, length, ldot)

    def kinetic_energy(self, body_rates: Array | None = None) -> tuple[Array, Array, Array]:
        """Kinetic energy (quadrotor translational + rotational, load, total), J, each shape (N,)."""
        return kinetic_energy(self.p, self.y, self.body_rates if body_rates is None else body_rates)


# --- the equations of dynamics.py over vehicles (their array forms) --------------------------


def kinetic_energy(p: BatchParams, y: Array, body_rates: Array) -> tuple[Array, Array, Array]:
    """Kinetic energy (quadrotor translational + rotational, load, total), J, of states y (rows, ...)
    with body FLU rates (3, ...) rad/s (dynamics.kinetic_energy)."""
    quad, load, total = _dyn.kinetic_energy(p, y, body_rates[0], body_rates[1], body_rates[2])
    return quad, load, total


def cable_tension(p: BatchParams, length: Array, ldot: Array) -> Array:
    """Cable tension (N), zero when slack, pushing or without a load, of cable lengths (m) and
    length rates (m/s) (dynamics.cable_tension)."""
    return np.broadcast_to(_dyn.cable_tension(p, length, ldot), np.shape(length))


def swing_of(n: Array) -> Array:
    """Swing angles (alpha, beta), rad, shape (2, ...), of cable unit vectors n (3, ...) (dynamics.swing_of)."""
    return np.array(_dyn.swing_of(n[0], n[1], n[2]))


def cable_geometry(y: Array) -> Geometry:
    """Cable length (m), unit vector from load to quadrotor (3, ...) and length rate (m/s) of states
    y (rows, ...) (dynamics.cable_geometry)."""
    length, nx, ny, nz, ldot = _dyn.cable_geometry(y)
    return length, np.array([nx, ny, nz]), ldot


def _pulse_force(pulse: Pulse, t: float | Array, n: Array, length: Array, m: Array) -> Array | None:
    """Force of a pulse on every load (3, N), N world ENU, or None outside it (as Pulse.force_on_load);
    t one time (s) for all, or one per vehicle."""
    if np.ndim(t):
        inside = np.asarray((pulse.start <= t) & (t < pulse.start + pulse.duration))
        if not inside.any():
            return None
        f = _pulse_force(pulse, pulse.start, n, length, m)
        return None if f is None else np.where(inside, f, 0.0)
    if not pulse.start <= t < pulse.start + pulse.duration:
        return None
    if isinstance(pulse, ForcePulse):
        return np.asarray(pulse.force, dtype=np.float64).reshape(3, 1)
    if not isinstance(pulse, SwingPulse):
        raise TypeError(f"unsupported pulse {pulse!r}")
    alpha, beta = swing_of(n)
    return np.array(_dist.swing_pulse_force(pulse.alpha_acc, pulse.beta_acc, alpha, beta, length, m))
