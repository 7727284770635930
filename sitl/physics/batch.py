"""N plants stepped together: the equations of `dynamics.py` and the step of `integrators.py`
run over numpy arrays (their array form, `common.numeric.array_form`: one source for both), so
each vehicle matches a `Plant` operation for operation.

Scope: both attitude models ("euler", the paper's Eq. 15, and "rigid", quaternion with motor
lag), torques applied directly (`step_wrench`) or rotor speeds (`step_rotors`), no ground,
integrators "euler" and "semi-implicit". Each vehicle has its
own `PlantParams` and wind; pulses are shared. State is an array of shape (22 or 23, N) in the
layout of `dynamics.py` (rows 0-2 position, 3-5 velocity, 6-8 load position, 9-11 load
velocity, then the model's attitude rows, then four rotor speeds); world ENU, SI units.
"""
from __future__ import annotations

from dataclasses import fields
from typing import Sequence

import numpy as np

from common.numeric import array_form
from sitl.physics.dynamics import ATT, ATT_SIZE
from sitl.physics.disturbances import ForcePulse, Pulse, SwingPulse, Wind
from sitl.physics.params import PlantParams

BATCH_INTEGRATORS = ("euler", "semi-implicit")
_dyn = array_form("sitl.physics.dynamics")  #: the equations of motion over arrays
_int = array_form("sitl.physics.integrators")
_dist = array_form("sitl.physics.disturbances")


class BatchParams:
    """PlantParams of N vehicles as arrays of shape (N,), one attribute per field."""

    def __init__(self, params: Sequence[PlantParams]) -> None:
        for f in fields(PlantParams):
            setattr(self, f.name, np.array([getattr(p, f.name) for p in params], dtype=float))
        self.has_load = self.m > 0.0
        self.m_safe = np.where(self.has_load, self.m, 1.0)  #: load mass with 1 kg where there is none


def thrust_direction(euler: np.ndarray) -> np.ndarray:
    """Body z axis in world ENU, shape (3, N), of Z-Y-X Euler angles of shape (3, N)."""
    return np.array(_dyn.euler_z_axis(euler[0], euler[1], euler[2]))


def body_rates_from_euler_rates(euler: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """Body FLU rates (p, q, r), shape (3, N), from Euler angles and their derivatives, rad/s."""
    cph, sph, cth, sth = np.cos(euler[0]), np.sin(euler[0]), np.cos(euler[1]), np.sin(euler[1])
    dphi, dtheta, dpsi = rates
    return np.array([dphi - dpsi * sth, dtheta * cph + dpsi * sph * cth, -dtheta * sph + dpsi * cph * cth])


def euler_rates_from_body_rates(euler: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angle derivatives, shape (3, N), from body FLU rates (p, q, r), rad/s."""
    cph, sph, cth = np.cos(euler[0]), np.sin(euler[0]), np.cos(euler[1])
    p, q, r = rates
    a = q * sph + r * cph
    return np.array([p + a * np.sin(euler[1]) / cth, q * cph - r * sph, a / cth])


def rotors_from_wrench(p: BatchParams, thrust: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """Rotor speeds, shape (4, N), rad/s clamped to [0, w_max], for thrusts (N) and torques (3, N)."""
    a = p.d * np.sqrt(0.5)
    b, c, e = torque[0] / a, torque[1] / a, torque[2] * p.c_T / p.c_M
    forces = np.array([thrust - b - c - e, thrust + b + c - e, thrust + b - c + e, thrust - b + c + e])
    w = np.sqrt(np.maximum(forces * (0.25 / p.c_T), 0.0))
    return np.minimum(w, p.w_max)


class BatchWind:
    """Winds of N vehicles (`Wind` each, or None for still air) evaluated together, world ENU m/s."""

    def __init__(self, winds: Sequence[Wind | None]) -> None:
        winds = [w or Wind() for w in winds]
        self.mean = np.array([w.mean for w in winds], dtype=float).T  # (3, N)
        self.gust = np.array([w.gust for w in winds], dtype=float)
        self.gusty = bool(np.any(self.gust != 0.0))
        self.phases = np.array([w._phases for w in winds], dtype=float).transpose(1, 2, 0)  # (3 axes, F, N)
        self.calm = not self.gusty and not np.any(self.mean != 0.0)

    def at(self, t: float) -> np.ndarray:
        """Wind velocity of every vehicle at time t (s), shape (3, N), as Wind.at."""
        if not self.gusty:
            return self.mean
        ph, scale = self.phases, self.gust / _dist.GUST_SCALE
        gusty = np.array([_dist.gust_axis(self.mean[i], scale, ph[i, 0], ph[i, 1], ph[i, 2], t) for i in range(3)])
        return np.where(self.gust == 0.0, self.mean, gusty)


class BatchPlant:
    """N quadrotor-cable-load plants (one attitude model, no ground) stepped at one rate."""

    def __init__(self, params: Sequence[PlantParams], model: str = "euler", integrator: str = "euler",
                 dt: float = 0.001, winds: Sequence[Wind | None] | None = None, pulses: Sequence[Pulse] = ()) -> None:
        if model not in ATT_SIZE:
            raise ValueError(f"unknown attitude model {model!r}; choose 'euler' or 'rigid'")
        if integrator not in BATCH_INTEGRATORS:
            raise ValueError(f"batch integrator {integrator!r} not supported; choose {', '.join(BATCH_INTEGRATORS)}")
        self.n = len(params)
        self.p = BatchParams(params)
        self.model = model
        self.r = ATT + ATT_SIZE[model]  #: first rotor row
        self.dt = dt
        self.integrator = integrator
        self.wind = BatchWind(winds if winds is not None else [None] * self.n)
        self.pulses = tuple(pulses)
        self.t = 0.0
        self.y = np.zeros((self.r + 4, self.n))
        self._geo: tuple | None = None
        self._thrust = self._torque = self._cmd = None  # held wrench, or rotor commands (rigid lag)
        self.reset()

    # --- initial state ------------------------------------------------------------------

    def reset(self, pos=(0.0, 0.0, 0.0), vel=(0.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0), rates=(0.0, 0.0, 0.0),
              swing=(0.0, 0.0), swing_rates=(0.0, 0.0), cable_length=None, cable_rate=0.0, t: float = 0.0) -> None:
        """Set every state as Plant.reset does; each argument a value for all or one per vehicle (last axis N)."""
        p, n = self.p, self.n

        def arr(v, rows: int) -> np.ndarray:
            return np.broadcast_to(np.asarray(v, dtype=float).reshape(rows, -1), (rows, n))

        pos, vel, euler, rates = arr(pos, 3), arr(vel, 3), arr(euler, 3), arr(rates, 3)
        (a, b), (da, db) = arr(swing, 2), arr(swing_rates, 2)
        length = p.L0 + p.m * p.g / p.k if cable_length is None else arr(cable_length, 1)[0]
        ldot = arr(cable_rate, 1)[0]
        ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
        nv = (sa * cb, sb, ca * cb)
        n_a = (ca * cb, 0.0, -sa * cb)
        n_b = (-sa * sb, cb, -ca * sb)
        y = np.zeros((self.r + 4, n))
        for i in range(3):
            y[i], y[3 + i] = pos[i], vel[i]
            y[6 + i] = pos[i] - length * nv[i]
            y[9 + i] = vel[i] - ldot * nv[i] - length * (da * n_a[i] + db * n_b[i])
        if self.model == "euler":
            y[12:15] = euler
            y[15:18] = euler_rates_from_body_rates(euler, rates)
        else:
            y[12:16] = quaternion_from_euler(euler)
            y[16:19] = rates
        y[self.r:] = np.sqrt((p.M + p.m) * p.g / (4.0 * p.c_T))
        self.y, self.t, self._geo = y, t, None

    # --- equations of motion ------------------------------------------------------------

    def geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cable length L (m), unit vectors n (3, N) from load to quadrotor, L_dot (m/s) of the current state."""
        if self._geo is None:
            self._geo = cable_geometry(self.y)
        return self._geo

    def _deriv(self, y: np.ndarray, geo: tuple, tension: np.ndarray | float | None) -> np.ndarray:
        """State derivative with the held wrench or the lagged rotors; tension None: from the state."""
        p, t, r = self.p, self.t, self.r
        length, n, ldot = geo
        T = cable_tension(p, length, ldot) if tension is None else tension
        if self._cmd is None:
            thrust, torque = self._thrust, self._torque
        else:
            thrust, torque = wrench_from_rotors(p, y[r:r + 4])
        w = self.wind.at(t)
        extra = 0.0
        for pulse in self.pulses:
            f = _pulse_force(pulse, t, n, length, p.m)
            if f is not None:
                extra = extra + f
        ex = np.zeros((3, self.n)) + extra
        lag = self._cmd is not None
        return np.array(_dyn.state_derivative(p, self.model == "euler", y, thrust, torque[0], torque[1], torque[2], T,
                                              n[0], n[1], n[2], w[0], w[1], w[2], ex[0], ex[1], ex[2], lag,
                                              self._cmd if lag else None))

    def derivative(self) -> np.ndarray:
        """Time derivative (rows, N) of the current state with the held inputs (as Dynamics.deriv)."""
        return self._deriv(self.y, self.geometry(), None)

    # --- stepping -----------------------------------------------------------------------

    def step_wrench(self, thrust: np.ndarray, torque: np.ndarray) -> None:
        """Advance dt seconds with collective thrusts (N,) in N and body torques (3, N) in N m."""
        self._cmd, self._thrust, self._torque = None, thrust, torque
        self.y[self.r:] = rotors_from_wrench(self.p, thrust, torque)
        self._advance()

    def step_rotors(self, speeds: np.ndarray) -> None:
        """Advance dt seconds with rotor speed commands (4, N), rad/s clamped to [0, w_max] (as Plant.step_rotors)."""
        cmd = np.clip(speeds, 0.0, self.p.w_max)
        if self.model == "rigid":
            self._cmd = cmd
        else:  # the Euler form has no motor dynamics: speeds act at once
            self._cmd = None
            self.y[self.r:] = cmd
            self._thrust, self._torque = wrench_from_rotors(self.p, cmd)
        self._advance()

    def _advance(self) -> None:
        """One integrator step of dt, then the quaternion renormalised (rigid), as Plant._advance."""
        y, h = self.y, self.dt
        if self.integrator == "euler":
            y = y + h * self._deriv(y, self.geometry(), None)
        else:
            y = self._semi_implicit(y, self.geometry(), h)
        if self.model == "rigid":
            y[12:16] = y[12:16] * (1.0 / np.sqrt(y[12] * y[12] + y[13] * y[13] + y[14] * y[14] + y[15] * y[15]))
        self.y, self.t, self._geo = y, self.t + self.dt, None

    def _semi_implicit(self, y: np.ndarray, geo: tuple, h: float) -> np.ndarray:
        """One symplectic-Euler step with the cable tension implicit along the cable (integrators.py's)."""
        p = self.p
        k = self._deriv(y, geo, 0.0)
        length, n, ldot = geo
        arel = n[0] * (k[3] - k[9]) + n[1] * (k[4] - k[10]) + n[2] * (k[5] - k[11])
        T = _int.implicit_tension(p, h, length, n[0], n[1], n[2], ldot, arel)
        lag = self._cmd is not None
        return np.array(_int.semi_implicit_update(p, self.model == "euler", y, k, h, T, n[0], n[1], n[2], lag,
                                                  self._cmd if lag else None))

    # --- outputs ------------------------------------------------------------------------

    @property
    def pos(self) -> np.ndarray:
        """Quadrotor positions, world ENU, m, shape (3, N)."""
        return self.y[0:3]

    @property
    def vel(self) -> np.ndarray:
        """Quadrotor velocities, world ENU, m/s, shape (3, N)."""
        return self.y[3:6]

    @property
    def euler(self) -> np.ndarray:
        """Z-Y-X Euler angles (phi, theta, psi), rad, shape (3, N)."""
        return self.y[12:15] if self.model == "euler" else euler_from_quaternion(self.y[12:16])

    @property
    def body_rates(self) -> np.ndarray:
        """Body FLU rates (p, q, r), rad/s, shape (3, N)."""
        if self.model == "euler":
            return body_rates_from_euler_rates(self.y[12:15], self.y[15:18])
        return self.y[16:19]

    @property
    def rotor_speeds(self) -> np.ndarray:
        """Rotor speeds in PX4 quad-X order, rad/s, shape (4, N)."""
        return self.y[self.r:]

    @property
    def swing(self) -> np.ndarray:
        """Swing angles (alpha, beta), rad, shape (2, N) (meaningless where there is no load)."""
        return swing_of(self.geometry()[1])

    @property
    def cable_length(self) -> np.ndarray:
        """Distances between quadrotors and loads, m, shape (N,)."""
        return self.geometry()[0]

    @property
    def tension(self) -> np.ndarray:
        """Cable tensions, N, shape (N,)."""
        length, _, ldot = self.geometry()
        return cable_tension(self.p, length, ldot)

    def kinetic_energy(self, body_rates: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Kinetic energy (quadrotor translational + rotational, load, total), J, each shape (N,)."""
        return kinetic_energy(self.p, self.y, self.body_rates if body_rates is None else body_rates)


def kinetic_energy(p: BatchParams, y: np.ndarray, body_rates: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kinetic energy (quadrotor translational + rotational, load, total), J, of states y (rows, N) with
    body rates (3, N) rad/s (dynamics.kinetic_energy)."""
    return _dyn.kinetic_energy(p, y, body_rates[0], body_rates[1], body_rates[2])


def cable_tension(p: BatchParams, length: np.ndarray, ldot: np.ndarray) -> np.ndarray:
    """Cable tension (N), zero when slack, pushing or without a load (dynamics.cable_tension)."""
    return np.broadcast_to(_dyn.cable_tension(p, length, ldot), np.shape(length))


def swing_of(n: np.ndarray) -> np.ndarray:
    """Swing angles (alpha, beta), rad, shape (2, N), of cable unit vectors n (3, N) (dynamics.swing_of)."""
    return np.array(_dyn.swing_of(n[0], n[1], n[2]))


def quaternion_from_euler(euler: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z), shape (4, N), of Z-Y-X Euler angles (3, N) (as frames.quaternion_from_euler)."""
    cr, sr = np.cos(euler[0] / 2.0), np.sin(euler[0] / 2.0)
    cp, sp = np.cos(euler[1] / 2.0), np.sin(euler[1] / 2.0)
    cy, sy = np.cos(euler[2] / 2.0), np.sin(euler[2] / 2.0)
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def euler_from_quaternion(q: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles (3, N), rad, of unit quaternions (4, N) (as frames.euler_from_quaternion)."""
    qw, qx, qy, qz = q
    s = np.clip(2.0 * (qw * qy - qz * qx), -1.0, 1.0)
    return np.array([np.arctan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy)), np.arcsin(s),
                     np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))])


def wrench_from_rotors(p: BatchParams, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Collective thrusts (N,) in N and body torques (3, N) in N m of rotor speeds (4, N) (as allocation)."""
    f1, f2, f3, f4 = p.c_T * w * w
    a = p.d * np.sqrt(0.5)
    km = p.c_M / p.c_T
    return f1 + f2 + f3 + f4, np.array([a * (-f1 + f2 + f3 - f4), a * (-f1 + f2 - f3 + f4), km * (-f1 - f2 + f3 + f4)])


def cable_geometry(y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cable length (N,), unit vector (3, N) and length rate (N,) of a state (rows, N) (dynamics.cable_geometry)."""
    length, nx, ny, nz, ldot = _dyn.cable_geometry(y)
    return length, np.array([nx, ny, nz]), ldot


def _pulse_force(pulse: Pulse, t: float, n: np.ndarray, length: np.ndarray, m: np.ndarray) -> np.ndarray | None:
    """Force of a pulse on every load (3, N), N world ENU, or None outside it (as Pulse.force_on_load)."""
    if not pulse.start <= t < pulse.start + pulse.duration:
        return None
    if isinstance(pulse, ForcePulse):
        return np.asarray(pulse.force, dtype=float).reshape(3, 1)
    if not isinstance(pulse, SwingPulse):
        raise TypeError(f"unsupported pulse {pulse!r}")
    alpha, beta = swing_of(n)
    return np.array(_dist.swing_pulse_force(pulse.alpha_acc, pulse.beta_acc, alpha, beta, length, m))
