"""Equations of motion of the quadrotor-cable-load system, pure functions of state, written once.

State vector layout (a flat list of floats, world ENU, SI units):
  0-2 quadrotor position, 3-5 its velocity, 6-8 load position, 9-11 load velocity,
  then the attitude block of the model, then the four rotor speeds (rad/s):
  - "euler" (paper Eq. 15): phi, theta, psi, and their time derivatives (12-17); rotors 18-21
  - "rigid": quaternion qw, qx, qy, qz (body to world), body FLU rates p, q, r (12-18); rotors 19-22
The cable is a spring-damper that never pushes: T = max(0, k (L - L0) + c L_dot) when L > L0.

Dual form (`common.numeric`): `cable_geometry`, `cable_tension`, `accelerations`,
`state_derivative` and the rest run on a state of floats (a list, `Dynamics`) and, through
`common.numeric.array_form`, on a state of rows over vehicles (`sitl.physics.batch`).
"""

from __future__ import annotations

from collections.abc import Sequence

from common.allocation import wrench_from_rotors
from common.frames import euler_rates_from_body_rates, quaternion_from_euler, thrust_direction
from common.numeric import asin, atan2, clamp, cos, maximum, safe_div, select, sin, sqrt, zeros_like
from sitl.physics.disturbances import Pulse, Wind
from sitl.physics.params import PlantParams

DUAL_FORM = True
Vec3 = tuple[float, float, float]
#: a state's accelerations: quadrotor and load (m/s^2, world ENU), then the attitude's (angular_accelerations)
Accelerations = tuple[float, float, float, float, float, float, float, float, float]

P, V, PL, VL, ATT = 0, 3, 6, 9, 12
ATT_SIZE = {"euler": 6, "rigid": 7}


def drag(v: float, K0: float, K1: float, K2: float) -> float:
    """Drag force along one axis opposing velocity v (m/s): -(K2/2 v^2 + K1 |v| + K0) sgn(v), N."""
    return select(v > 0.0, -(0.5 * K2 * v * v + K1 * v + K0), select(v < 0.0, 0.5 * K2 * v * v - K1 * v + K0, 0.0))


def dry_drag(v: float, K0: float) -> float:
    """drag(v, K0, 0, 0), N: -K0 sgn(v), the same number for every finite v in three array operations
    instead of twelve (the load's linear and quadratic drag are written in `accelerations`)."""
    return select(v > 0.0, -K0, select(v < 0.0, K0, 0.0))


def cable_geometry(y: list[float]) -> tuple[float, float, float, float, float]:
    """Cable length L (m), unit vector n from load to quadrotor, and L_dot (m/s) of state y
    (L = 0, n = e3, L_dot = 0 when the two coincide)."""
    dx, dy, dz = y[0] - y[6], y[1] - y[7], y[2] - y[8]
    length = sqrt(dx * dx + dy * dy + dz * dz)
    ok = length >= 1e-12
    d = select(ok, length, 1.0)
    nx, ny, nz = select(ok, dx / d, 0.0), select(ok, dy / d, 0.0), select(ok, dz / d, 1.0)
    ldot = select(ok, nx * (y[3] - y[9]) + ny * (y[4] - y[10]) + nz * (y[5] - y[11]), 0.0)
    return select(ok, length, 0.0), nx, ny, nz, ldot


def cable_tension(p: PlantParams, length: float, length_rate: float) -> float:
    """Cable tension (N): k (L - L0) + c L_dot when taut and pulling, else 0 (it never pushes)."""
    t = p.k * (length - p.L0) + p.c * length_rate
    return select(p.has_load & (length > p.L0), maximum(t, 0.0), 0.0)


def load_contact(
    p: PlantParams, y: list[float], held: bool
) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float]:
    """Vehicle and load positions (m) and velocities (m/s), rows 0-11 of state y, after their contact: the
    load cannot come nearer than p.contact_radius to the vehicle's centre. Touching, both are pushed
    apart along the line between them in inverse proportion to their masses and their approach along it
    stops (an inelastic, frictionless impact: momentum kept); held: the load rests on the ground, so the
    vehicle above it takes the whole push. Unchanged when apart or without a load."""
    dx, dy, dz = y[0] - y[6], y[1] - y[7], y[2] - y[8]
    dist = sqrt(dx * dx + dy * dy + dz * dz)
    ok = dist >= 1e-12
    d = select(ok, dist, 1.0)
    nx, ny, nz = select(ok, dx / d, 0.0), select(ok, dy / d, 0.0), select(ok, dz / d, 1.0)
    touch = p.has_load & (dist < p.contact_radius)
    wq = select(held & (nz > 0.0), 1.0, safe_div(p.m, p.M + p.m))  # the vehicle's share of the separation
    wl = 1.0 - wq
    s = select(touch, p.contact_radius - dist, 0.0)
    vn = nx * (y[3] - y[9]) + ny * (y[4] - y[10]) + nz * (y[5] - y[11])  # > 0: separating
    dv = select(touch & (vn < 0.0), 0.0 - vn, 0.0)
    sq, sl, vq, vl = wq * s, wl * s, wq * dv, wl * dv
    return (
        y[0] + sq * nx,
        y[1] + sq * ny,
        y[2] + sq * nz,
        y[3] + vq * nx,
        y[4] + vq * ny,
        y[5] + vq * nz,
        y[6] - sl * nx,
        y[7] - sl * ny,
        y[8] - sl * nz,
        y[9] - vl * nx,
        y[10] - vl * ny,
        y[11] - vl * nz,
    )


def swing_of(nx: float, ny: float, nz: float) -> tuple[float, float]:
    """Swing angles (alpha, beta), rad, of the cable direction n = (sin a cos b, sin b, cos a cos b)."""
    return atan2(nx, nz), asin(clamp(ny, -1.0, 1.0))


def kinetic_energy(p: PlantParams, y: list[float], wp: float, wq: float, wr: float) -> tuple[float, float, float]:
    """Kinetic energy (quadrotor translational + rotational, load, total), J, of state y with body
    FLU rates (wp, wq, wr) rad/s."""
    quad = 0.5 * p.M * (y[3] ** 2 + y[4] ** 2 + y[5] ** 2) + 0.5 * (p.Ixx * wp * wp + p.Iyy * wq * wq + p.Izz * wr * wr)
    load = 0.5 * p.m * (y[9] ** 2 + y[10] ** 2 + y[11] ** 2)
    return quad, load, quad + load


def quaternion_z_axis(qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float]:
    """Body z axis in world ENU of a unit quaternion (w, x, y, z), body to world."""
    return 2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy)


def quaternion_rate(
    qw: float, qx: float, qy: float, qz: float, wp: float, wq: float, wr: float
) -> tuple[float, float, float, float]:
    """Twice the time derivative of a quaternion (w, x, y, z) turning at body FLU rates (p, q, r), 1/s."""
    return (
        -qx * wp - qy * wq - qz * wr,
        qw * wp + qy * wr - qz * wq,
        qw * wq - qx * wr + qz * wp,
        qw * wr + qx * wq - qy * wp,
    )


def accelerations(
    p: PlantParams,
    y: list[float],
    u1: float,
    a0: float,
    a1: float,
    a2: float,
    T: float,
    nx: float,
    ny: float,
    nz: float,
    wx: float,
    wy: float,
    wz: float,
    ex: float,
    ey: float,
    ez: float,
) -> tuple[float, float, float, float, float, float]:
    """Accelerations (m/s^2, world ENU) of the quadrotor and the load: thrust u1 (N) along the body z
    axis (a0, a1, a2), cable tension T (N) along n (load to quadrotor), drag in the wind
    (wx, wy, wz) m/s, gravity, and an extra force (ex, ey, ez) N on the load. Without a load,
    the load point moves with the quadrotor."""
    qx, qy, qz = y[3] - wx, y[4] - wy, y[5] - wz
    M, k1, k2 = p.M, p.quad_K1, 0.5 * p.quad_K2
    ax = (u1 * a0 - T * nx - (k2 * abs(qx) + k1) * qx) / M
    ay = (u1 * a1 - T * ny - (k2 * abs(qy) + k1) * qy) / M
    az = (u1 * a2 - T * nz - (k2 * abs(qz) + k1) * qz) / M - p.g
    lx, ly, lz = y[9] - wx, y[10] - wy, y[11] - wz
    k0, k1, k2 = p.K0, p.K1, 0.5 * p.K2
    fx = T * nx - (k2 * abs(lx) + k1) * lx + dry_drag(lx, k0) + ex
    fy = T * ny - (k2 * abs(ly) + k1) * ly + dry_drag(ly, k0) + ey
    fz = T * nz - (k2 * abs(lz) + k1) * lz + dry_drag(lz, k0) + ez
    m, has_load = p.m, p.has_load
    return (
        ax,
        ay,
        az,
        select(has_load, safe_div(fx, m), ax),
        select(has_load, safe_div(fy, m), ay),
        select(has_load, safe_div(fz, m) - p.g, az),
    )


def initial_state(
    euler_model: bool,
    pos: Vec3,
    vel: Vec3,
    euler: Vec3,
    rates: Vec3,
    swing: tuple[float, float],
    swing_rates: tuple[float, float],
    length: float,
    cable_rate: float,
    rotors: Sequence[float],
) -> list[float]:
    """The state (layout of this module) of a quadrotor at pos (m), vel (m/s), Z-Y-X Euler angles (rad)
    and body FLU rates (rad/s), its load on a cable of length (m) and rate (m/s) at swing angles
    (alpha, beta) rad with rates rad/s, and rotor speeds rad/s."""
    a, b = swing
    da, db = swing_rates
    ca, sa, cb, sb = cos(a), sin(a), cos(b), sin(b)
    n = (sa * cb, sb, ca * cb)
    n_a = (ca * cb, 0.0, -sa * cb)  # dn/dalpha
    n_b = (-sa * sb, cb, -ca * sb)  # dn/dbeta
    y = [pos[0], pos[1], pos[2], vel[0], vel[1], vel[2]]
    y += [pos[0] - length * n[0], pos[1] - length * n[1], pos[2] - length * n[2]]
    y += [vel[i] - cable_rate * n[i] - length * (da * n_a[i] + db * n_b[i]) for i in range(3)]
    if euler_model:
        dphi, dtheta, dpsi = euler_rates_from_body_rates(euler, rates)
        y += [euler[0], euler[1], euler[2], dphi, dtheta, dpsi]
    else:
        qw, qx, qy, qz = quaternion_from_euler(euler[0], euler[1], euler[2])
        y += [qw, qx, qy, qz, rates[0], rates[1], rates[2]]
    y += [rotors[0], rotors[1], rotors[2], rotors[3]]
    return y


def state_derivative(
    p: PlantParams,
    euler_model: bool,
    y: list[float],
    u1: float,
    tx: float,
    ty: float,
    tz: float,
    T: float,
    nx: float,
    ny: float,
    nz: float,
    wx: float,
    wy: float,
    wz: float,
    ex: float,
    ey: float,
    ez: float,
    lag: bool,
    cmd: tuple[float, ...],
) -> list[float]:
    """Full state derivative in the layout of this module: thrust u1 (N), body torques (N m), tension T
    (N) along n, wind (m/s), extra load force (N); lag: rotors follow cmd (rad/s) with tau_motor."""
    r = ATT + (6 if euler_model else 7)
    if euler_model:
        a0, a1, a2 = thrust_direction(y[12], y[13], y[14])
    else:
        a0, a1, a2 = quaternion_z_axis(y[12], y[13], y[14], y[15])
    ax, ay, az, alx, aly, alz = accelerations(p, y, u1, a0, a1, a2, T, nx, ny, nz, wx, wy, wz, ex, ey, ez)
    b0, b1, b2 = angular_accelerations(p, euler_model, y, tx, ty, tz)
    if lag:
        tau = p.tau_motor
        w0, w1 = (cmd[0] - y[r]) / tau, (cmd[1] - y[r + 1]) / tau
        w2, w3 = (cmd[2] - y[r + 2]) / tau, (cmd[3] - y[r + 3]) / tau
    else:
        w0 = w1 = w2 = w3 = zeros_like(y[0])
    # each model's derivative built as one list (no list grown by +=: a compiled step's fewest objects)
    if euler_model:
        return [
            y[3], y[4], y[5], ax, ay, az, y[9], y[10], y[11], alx, aly, alz,
            y[15], y[16], y[17], b0, b1, b2, w0, w1, w2, w3,
        ]  # fmt: skip
    d0, d1, d2, d3 = quaternion_rate(y[12], y[13], y[14], y[15], y[16], y[17], y[18])
    return [
        y[3],
        y[4],
        y[5],
        ax,
        ay,
        az,
        y[9],
        y[10],
        y[11],
        alx,
        aly,
        alz,
        0.5 * d0,
        0.5 * d1,
        0.5 * d2,
        0.5 * d3,
        b0,
        b1,
        b2,
        w0,
        w1,
        w2,
        w3,
    ]


def angular_accelerations(
    p: PlantParams, euler_model: bool, y: list[float], tx: float, ty: float, tz: float
) -> tuple[float, float, float]:
    """The attitude's second derivatives under body torques (tx, ty, tz) N m, with the rotors' gyroscopic
    torque: of (phi, theta, psi), rad/s^2, in the Euler model (paper Eq. 15); of the body FLU rates
    (p, q, r), rad/s^2, in the rigid one (state_derivative's rows 15-17 or 16-18)."""
    r = ATT + (6 if euler_model else 7)
    jo = p.J_rp * (y[r] + y[r + 1] - y[r + 2] - y[r + 3])
    if euler_model:  # paper Eq. 15
        dphi, dtheta, dpsi = y[15], y[16], y[17]
        return (
            (tx + dtheta * dpsi * (p.Iyy - p.Izz) - jo * dtheta) / p.Ixx,
            (ty + dphi * dpsi * (p.Izz - p.Ixx) + jo * dphi) / p.Iyy,
            (tz + dphi * dtheta * (p.Ixx - p.Iyy)) / p.Izz,
        )
    wp, wq, wr = y[16], y[17], y[18]  # rigid body
    return (
        (tx + (p.Iyy - p.Izz) * wq * wr - jo * wq) / p.Ixx,
        (ty + (p.Izz - p.Ixx) * wp * wr + jo * wp) / p.Iyy,
        (tz + (p.Ixx - p.Iyy) * wp * wq) / p.Izz,
    )


class Dynamics:
    """Right-hand side of the ODE for one attitude model, with the current inputs held (one vehicle)."""

    def __init__(self, params: PlantParams, model: str, wind: Wind | None, pulses: Sequence[Pulse]) -> None:
        if model not in ATT_SIZE:
            raise ValueError(f"unknown attitude model {model!r}; choose 'euler' or 'rigid'")
        self.p = params
        self.airframe = params.airframe
        self.model = model
        self.euler_model = model == "euler"
        self.rotor_index = ATT + ATT_SIZE[model]
        self.size = self.rotor_index + 4
        self.wind = wind
        self.pulses = tuple(pulses)
        self.has_load = params.has_load
        self.thrust = 0.0
        self.torque: Vec3 = (0.0, 0.0, 0.0)
        self.rotor_cmd: tuple[float, ...] | None = None  # rotor lag active when set (rigid model)

    def thrust_direction(self, y: list[float]) -> Vec3:
        """Body z axis in world ENU for state y."""
        if self.model == "euler":
            return thrust_direction(y[12], y[13], y[14])
        return quaternion_z_axis(y[12], y[13], y[14], y[15])

    @staticmethod
    def swing_of(nx: float, ny: float, nz: float) -> tuple[float, float]:
        """Swing angles (alpha, beta), rad, of the cable direction n."""
        return swing_of(nx, ny, nz)

    def wrench(self, y: list[float]) -> tuple[float, Vec3]:
        """Thrust (N) and torques (N m) acting now: from the lagged rotors, or the held inputs."""
        if self.rotor_cmd is None:
            return self.thrust, self.torque
        r = self.rotor_index
        return wrench_from_rotors(self.airframe, y[r : r + 4])

    def deriv(self, t: float, y: list[float], tension: float | None = None) -> list[float]:
        """Full state derivative at time t (s); tension None: the cable's, from the state."""
        return self.deriv_at(t, y, cable_geometry(y), tension)

    def deriv_at(
        self, t: float, y: list[float], geometry: tuple[float, float, float, float, float], tension: float | None
    ) -> list[float]:
        """As deriv, with the cable geometry of y (`cable_geometry(y)`) already computed by the caller."""
        u1, tx, ty, tz, T, nx, ny, nz, wx, wy, wz, ex, ey, ez = self.inputs(t, y, geometry, tension)
        cmd = self.rotor_cmd
        return state_derivative(
            self.p,
            self.euler_model,
            y,
            u1,
            tx,
            ty,
            tz,
            T,
            nx,
            ny,
            nz,
            wx,
            wy,
            wz,
            ex,
            ey,
            ez,
            cmd is not None,
            _ZERO4 if cmd is None else cmd,
        )

    def accelerations_at(
        self, t: float, y: list[float], geometry: tuple[float, float, float, float, float], tension: float | None
    ) -> Accelerations:
        """The rows of deriv_at a semi-implicit step reads, without the rest of the derivative: the quadrotor's and
        the load's accelerations (m/s^2, world ENU, rows 3-5 and 9-11) and the attitude's (angular_accelerations)."""
        u1, tx, ty, tz, T, nx, ny, nz, wx, wy, wz, ex, ey, ez = self.inputs(t, y, geometry, tension)
        p = self.p
        if self.euler_model:
            a0, a1, a2 = thrust_direction(y[12], y[13], y[14])
        else:
            a0, a1, a2 = quaternion_z_axis(y[12], y[13], y[14], y[15])
        ax, ay, az, alx, aly, alz = accelerations(p, y, u1, a0, a1, a2, T, nx, ny, nz, wx, wy, wz, ex, ey, ez)
        b0, b1, b2 = angular_accelerations(p, self.euler_model, y, tx, ty, tz)
        return ax, ay, az, alx, aly, alz, b0, b1, b2

    def inputs(
        self, t: float, y: list[float], geometry: tuple[float, float, float, float, float], tension: float | None
    ) -> tuple[float, float, float, float, float, float, float, float, float, float, float, float, float, float]:
        """What acts at time t (s) on state y of cable geometry `geometry`: thrust (N), body torques (N m), tension
        (N; None: the cable's, from the state) along the unit vector n, wind (m/s), extra force on the load (N)."""
        p = self.p
        u1, (tx, ty, tz) = self.wrench(y)
        length, nx, ny, nz, ldot = geometry
        T = cable_tension(p, length, ldot) if tension is None else tension
        wx, wy, wz = (0.0, 0.0, 0.0) if self.wind is None else self.wind.at(t)
        ex = ey = ez = 0.0
        if self.has_load:
            for pulse in self.pulses:
                extra = pulse.force_on_load(t, *swing_of(nx, ny, nz), length, p.m)
                if extra is not None:
                    ex, ey, ez = ex + extra[0], ey + extra[1], ez + extra[2]
        return u1, tx, ty, tz, T, nx, ny, nz, wx, wy, wz, ex, ey, ez


_ZERO4 = (0.0, 0.0, 0.0, 0.0)
