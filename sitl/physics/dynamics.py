"""Equations of motion of the quadrotor-cable-load system (MODEL.md section 3), pure functions of state.

State vector layout (a flat list of floats, world ENU, SI units):
  0-2 quadrotor position, 3-5 its velocity, 6-8 load position, 9-11 load velocity,
  then the attitude block of the model, then the four rotor speeds (rad/s):
  - "euler" (paper Eq. 15): phi, theta, psi, and their time derivatives (12-17); rotors 18-21
  - "rigid": quaternion qw, qx, qy, qz (body to world), body FLU rates p, q, r (12-18); rotors 19-22
The cable is a spring-damper that never pushes: T = max(0, k (L - L0) + c L_dot) when L > L0.
"""
from __future__ import annotations

from math import asin, atan2, cos, sin, sqrt
from typing import Sequence

from common import frames
from common.allocation import wrench_from_rotors
from sitl.physics.disturbances import Pulse, Wind
from sitl.physics.params import PlantParams

Vec3 = tuple[float, float, float]

P, V, PL, VL, ATT = 0, 3, 6, 9, 12
ATT_SIZE = {"euler": 6, "rigid": 7}


def drag(v: float, K0: float, K1: float, K2: float) -> float:
    """Drag force along one axis opposing velocity v (m/s): -(K2/2 v^2 + K1 |v| + K0) sgn(v), N."""
    if v > 0.0:
        return -(0.5 * K2 * v * v + K1 * v + K0)
    if v < 0.0:
        return 0.5 * K2 * v * v - K1 * v + K0
    return 0.0


def cable_geometry(y: list[float]) -> tuple[float, float, float, float, float]:
    """Cable length L (m), unit vector n from load to quadrotor, and L_dot (m/s)."""
    dx, dy, dz = y[0] - y[6], y[1] - y[7], y[2] - y[8]
    length = sqrt(dx * dx + dy * dy + dz * dz)
    if length < 1e-12:
        return 0.0, 0.0, 0.0, 1.0, 0.0
    nx, ny, nz = dx / length, dy / length, dz / length
    return length, nx, ny, nz, nx * (y[3] - y[9]) + ny * (y[4] - y[10]) + nz * (y[5] - y[11])


def cable_tension(p: PlantParams, length: float, length_rate: float) -> float:
    """Cable tension (N): k (L - L0) + c L_dot when taut and pulling, else 0 (it never pushes)."""
    if not p.has_load or length <= p.L0:
        return 0.0
    t = p.k * (length - p.L0) + p.c * length_rate
    return t if t > 0.0 else 0.0


class Dynamics:
    """Right-hand side of the ODE for one attitude model, with the current inputs held."""

    def __init__(self, params: PlantParams, model: str, wind: Wind | None, pulses: Sequence[Pulse]) -> None:
        if model not in ATT_SIZE:
            raise ValueError(f"unknown attitude model {model!r}; choose 'euler' or 'rigid'")
        self.p = params
        self.airframe = params.airframe
        self.model = model
        self.rotor_index = ATT + ATT_SIZE[model]
        self.size = self.rotor_index + 4
        self.wind = wind
        self.pulses = tuple(pulses)
        self.has_load = params.has_load
        self.thrust = 0.0
        self.torque: Vec3 = (0.0, 0.0, 0.0)
        self.rotor_cmd: tuple[float, ...] | None = None  # rotor lag active when set (rigid model)
        self.deriv = self._deriv_euler if model == "euler" else self._deriv_rigid

    def thrust_direction(self, y: list[float]) -> Vec3:
        """Body z axis in world ENU for state y."""
        if self.model == "euler":
            return frames.thrust_direction(y[12], y[13], y[14])
        qw, qx, qy, qz = y[12], y[13], y[14], y[15]
        return (2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))

    def translational(self, t: float, y: list[float], u1: float, a: Vec3, tension: float | None) -> list[float]:
        """Derivatives of positions and velocities of both masses (12 values); tension None: from the state."""
        p = self.p
        vx, vy, vz, vlx, vly, vlz = y[3], y[4], y[5], y[9], y[10], y[11]
        dx, dy, dz = y[0] - y[6], y[1] - y[7], y[2] - y[8]
        length = sqrt(dx * dx + dy * dy + dz * dz)
        if length > 1e-12:
            nx, ny, nz = dx / length, dy / length, dz / length
        else:
            nx, ny, nz = 0.0, 0.0, 1.0
        if tension is not None:
            T = tension
        elif length > p.L0 and self.has_load:
            T = p.k * (length - p.L0) + p.c * (nx * (vx - vlx) + ny * (vy - vly) + nz * (vz - vlz))
            if T < 0.0:
                T = 0.0
        else:
            T = 0.0
        if self.wind is not None:
            wx, wy, wz = self.wind.at(t)
            qx, qy, qz = vx - wx, vy - wy, vz - wz
        else:
            wx = wy = wz = 0.0
            qx, qy, qz = vx, vy, vz
        M, k1, k2 = p.M, p.quad_K1, 0.5 * p.quad_K2
        ax = (u1 * a[0] - T * nx - (k2 * abs(qx) + k1) * qx) / M
        ay = (u1 * a[1] - T * ny - (k2 * abs(qy) + k1) * qy) / M
        az = (u1 * a[2] - T * nz - (k2 * abs(qz) + k1) * qz) / M - p.g
        if not self.has_load:
            return [vx, vy, vz, ax, ay, az, vlx, vly, vlz, ax, ay, az]
        lx, ly, lz = vlx - wx, vly - wy, vlz - wz
        k0, k1, k2 = p.K0, p.K1, 0.5 * p.K2
        fx = T * nx - (k2 * abs(lx) + k1) * lx
        fy = T * ny - (k2 * abs(ly) + k1) * ly
        fz = T * nz - (k2 * abs(lz) + k1) * lz
        if k0:
            fx, fy, fz = fx + drag(lx, k0, 0.0, 0.0), fy + drag(ly, k0, 0.0, 0.0), fz + drag(lz, k0, 0.0, 0.0)
        for pulse in self.pulses:
            extra = pulse.force_on_load(t, *self.swing_of(nx, ny, nz), length, p.m)
            if extra is not None:
                fx, fy, fz = fx + extra[0], fy + extra[1], fz + extra[2]
        m = p.m
        return [vx, vy, vz, ax, ay, az, vlx, vly, vlz, fx / m, fy / m, fz / m - p.g]

    @staticmethod
    def swing_of(nx: float, ny: float, nz: float) -> tuple[float, float]:
        """Swing angles (alpha, beta), rad, of the cable direction n = (sin a cos b, sin b, cos a cos b)."""
        ny = ny if ny < 1.0 else 1.0  # equal to max(-1, min(1, ny)), faster than the builtins
        return atan2(nx, nz), asin(ny if ny > -1.0 else -1.0)

    def wrench(self, y: list[float]) -> tuple[float, Vec3]:
        """Thrust (N) and torques (N m) acting now: from the lagged rotors, or the held inputs."""
        if self.rotor_cmd is None:
            return self.thrust, self.torque
        r = self.rotor_index
        return wrench_from_rotors(self.airframe, y[r : r + 4])

    def rotor_derivative(self, y: list[float]) -> list[float]:
        """Rotor speed derivatives (rad/s^2): first-order lag towards the commands, or 0."""
        cmd = self.rotor_cmd
        if cmd is None:
            return [0.0, 0.0, 0.0, 0.0]
        r, tau = self.rotor_index, self.p.tau_motor
        return [(cmd[0] - y[r]) / tau, (cmd[1] - y[r + 1]) / tau, (cmd[2] - y[r + 2]) / tau, (cmd[3] - y[r + 3]) / tau]

    def _deriv_euler(self, t: float, y: list[float], tension: float | None = None) -> list[float]:
        """Full state derivative, Euler-angle attitude model (paper Eq. 15)."""
        p = self.p
        u1, (tx, ty, tz) = (self.thrust, self.torque) if self.rotor_cmd is None else self.wrench(y)
        phi, theta, psi, dphi, dtheta, dpsi = y[12], y[13], y[14], y[15], y[16], y[17]
        cph, sph, cth, sth, cps, sps = cos(phi), sin(phi), cos(theta), sin(theta), cos(psi), sin(psi)
        a = (cph * sth * cps + sph * sps, cph * sth * sps - sph * cps, cph * cth)
        out = self.translational(t, y, u1, a, tension)
        jo = p.J_rp * (y[18] + y[19] - y[20] - y[21])
        out += (
            dphi, dtheta, dpsi,
            (tx + dtheta * dpsi * (p.Iyy - p.Izz) - jo * dtheta) / p.Ixx,
            (ty + dphi * dpsi * (p.Izz - p.Ixx) + jo * dphi) / p.Iyy,
            (tz + dphi * dtheta * (p.Ixx - p.Iyy)) / p.Izz,
        )
        out += self.rotor_derivative(y) if self.rotor_cmd is not None else _ZERO4
        return out

    def _deriv_rigid(self, t: float, y: list[float], tension: float | None = None) -> list[float]:
        """Full state derivative, rigid-body (quaternion) attitude model with rotor gyroscopic torque."""
        p = self.p
        u1, (tx, ty, tz) = (self.thrust, self.torque) if self.rotor_cmd is None else self.wrench(y)
        qw, qx, qy, qz, wp, wq, wr = y[12], y[13], y[14], y[15], y[16], y[17], y[18]
        a = (2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))
        out = self.translational(t, y, u1, a, tension)
        jo = p.J_rp * (y[19] + y[20] - y[21] - y[22])
        out += (
            0.5 * (-qx * wp - qy * wq - qz * wr),
            0.5 * (qw * wp + qy * wr - qz * wq),
            0.5 * (qw * wq - qx * wr + qz * wp),
            0.5 * (qw * wr + qx * wq - qy * wp),
            (tx + (p.Iyy - p.Izz) * wq * wr - jo * wq) / p.Ixx,
            (ty + (p.Izz - p.Ixx) * wp * wr + jo * wp) / p.Iyy,
            (tz + (p.Ixx - p.Iyy) * wp * wq) / p.Izz,
        )
        out += self.rotor_derivative(y) if self.rotor_cmd is not None else _ZERO4
        return out


_ZERO4 = (0.0, 0.0, 0.0, 0.0)
