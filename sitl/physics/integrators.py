"""Fixed-step integrators for the plant ODE: forward Euler (the paper's), RK4, and semi-implicit.

- "euler": y += h f(y). The cable's spring-damper mode along the cable, s^2 + a s + b = 0 with
  a = c/mu, b = k/mu (mu the reduced mass), grows unless |1 + h lambda| < 1 for both roots:
  h < a/b = c/k when they are complex (stiff cables), h < 2/|lambda|max when real (light loads,
  h c (1/m + 1/M) < 2). The step is split into as many substeps as keep h within half of that
  limit (`euler_step_limit`), so one substep for every load and cable of the paper's range.
- "rk4": classic fourth order; the step is split into as many substeps as keep the cable's
  damping and spring modes inside RK4's stability region (h lambda < 2.5), so any load is stable.
- `stable_substeps` gives the count for each integrator, and refuses (ValueError naming the
  limit) a cable that would need more than MAX_SUBSTEPS, or that forward Euler cannot damp at
  any step (c = 0).
- "semi-implicit" (default): symplectic Euler with the cable force solved implicitly along
  the cable: unconditionally stable for the cable, one derivative evaluation per step.
  `implicit_tension` and `semi_implicit_update` are dual form (`common.numeric`): the batched
  plant runs the same source over vehicles.
"""

from __future__ import annotations

from collections.abc import Callable
from math import ceil, inf
from math import sqrt as fsqrt

from common.numeric import add_scaled, exp, maximum, safe_div, select, sqrt
from sitl.physics.dynamics import Accelerations, Dynamics, cable_geometry, quaternion_rate
from sitl.physics.params import PlantParams

DUAL_FORM = True

INTEGRATORS = ("semi-implicit", "rk4", "euler")


def euler_step(dyn: Dynamics, t: float, y: list[float], h: float) -> list[float]:
    """One forward-Euler step of length h (s)."""
    return euler_update(y, dyn.deriv(t, y), h)


def euler_update(y: list[float], k: list[float], h: float) -> list[float]:
    """The state after a forward-Euler step of h (s) with derivative k: y + h k."""
    return add_scaled(y, h, k)


def rk4_step(dyn: Dynamics, t: float, y: list[float], h: float) -> list[float]:
    """One classic Runge-Kutta 4 step of length h (s)."""
    f, hh = dyn.deriv, 0.5 * h
    k1 = f(t, y)
    k2 = f(t + hh, [a + hh * b for a, b in zip(y, k1)])
    k3 = f(t + hh, [a + hh * b for a, b in zip(y, k2)])
    k4 = f(t + h, [a + h * b for a, b in zip(y, k3)])
    h6 = h / 6.0
    return [a + h6 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]


#: substeps of one step at most: a cable that needs more is refused
MAX_SUBSTEPS = 1000
#: forward Euler's substep is kept within this fraction of its stability limit
EULER_MARGIN = 0.5


def rk4_substeps(dyn: Dynamics, h: float) -> int:
    """Number of RK4 substeps per step of h (s) that keeps the cable modes stable."""
    return _rk4_substeps(dyn.p, h)


def _rk4_substeps(p: PlantParams, h: float) -> int:
    if not p.has_load:
        return 1
    inv_mu = 1.0 / p.m + 1.0 / p.M
    stiffest = max(p.c * inv_mu, fsqrt(p.k * inv_mu))
    return max(1, ceil(h * stiffest / 2.5))


def euler_step_limit(p: PlantParams) -> float:
    """Longest forward-Euler step (s) at which the cable's spring-damper mode along the cable does not
    grow: |1 + h lambda| < 1 for both roots of s^2 + a s + b = 0, a = c/mu (1/s), b = k/mu (1/s^2), mu
    the reduced mass; inf without a load, 0 for an undamped cable (c = 0, k > 0)."""
    if not p.has_load:
        return inf
    inv_mu = 1.0 / p.m + 1.0 / p.M
    a, b = p.c * inv_mu, p.k * inv_mu
    disc = a * a - 4.0 * b
    if disc < 0.0:  # a complex pair: 1 + 2 h Re(lambda) + h^2 |lambda|^2 < 1
        return a / b
    fastest = 0.5 * (a + fsqrt(disc))
    return inf if fastest == 0.0 else 2.0 / fastest


def stable_substeps(p: PlantParams, integrator: str, h: float) -> int:
    """Substeps per step of h (s) that keep integrator stable for the cable of p; ValueError naming the
    limit when it would take more than MAX_SUBSTEPS, or forever (forward Euler, c = 0)."""
    if integrator == "semi-implicit":
        return 1  # the cable force is implicit along the cable: stable for any k, c and load
    if integrator == "rk4":
        n = _rk4_substeps(p, h)
        limit = h / n
    elif integrator == "euler":
        limit = EULER_MARGIN * euler_step_limit(p)
        if limit == 0.0:
            raise ValueError(
                f"forward Euler cannot integrate an undamped cable (c = 0, k = {p.k:g} N/m) stably at any "
                "step; give it damping or use the semi-implicit or rk4 integrator"
            )
        n = 1 if h <= limit else ceil(h / limit)
    else:
        stepper(integrator)  # names the known ones
        return 1
    if n > MAX_SUBSTEPS:
        raise ValueError(
            f"{integrator} integrator: a cable of k = {p.k:g} N/m, c = {p.c:g} N s/m with a {p.m:g} kg load "
            f"needs steps of at most {limit * 1e3:.3g} ms, {n} substeps of the {h * 1e3:g} ms step, above the "
            f"limit of {MAX_SUBSTEPS}; use the semi-implicit integrator (stable for any cable) or a softer cable"
        )
    return n


def implicit_tension(
    p: PlantParams, h: float, length: float, nx: float, ny: float, nz: float, ldot: float, a: Accelerations
) -> float:
    """Cable tension (N) over a step of h (s) solved implicitly along the cable: length L (m), unit
    vector n, L_dot (m/s), a the accelerations of every force but the cable's (Dynamics.accelerations_at)."""
    arel = nx * (a[0] - a[3]) + ny * (a[1] - a[4]) + nz * (a[2] - a[5])  # along n, m/s^2
    inv_mu = 1.0 / p.M + safe_div(1.0, p.m)
    u1 = (ldot + h * arel - h * inv_mu * p.k * (length - p.L0)) / (1.0 + h * inv_mu * (p.c + h * p.k))
    T = p.k * (length + h * u1 - p.L0) + p.c * u1
    return select(p.has_load & (length > 0.0) & (length + h * u1 > p.L0), maximum(T, 0.0), 0.0)


def unit_quaternion(qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float, float]:
    """A quaternion (w, x, y, z) scaled to unit length."""
    s = 1.0 / sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    return qw * s, qx * s, qy * s, qz * s


def semi_implicit_update(
    p: PlantParams,
    euler_model: bool,
    y: list[float],
    a: Accelerations,
    h: float,
    T: float,
    nx: float,
    ny: float,
    nz: float,
    lag: bool,
    cmd: tuple[float, ...],
) -> list[float]:
    """The state after a symplectic-Euler step of h (s): a the accelerations without the cable force
    (Dynamics.accelerations_at), T (N) the implicit tension along n; velocities first, positions from the new
    velocities."""
    tq, tl = T / p.M, safe_div(T, p.m)
    vx = y[3] + h * (a[0] - tq * nx)
    vy = y[4] + h * (a[1] - tq * ny)
    vz = y[5] + h * (a[2] - tq * nz)
    lx = y[9] + h * (a[3] + tl * nx)
    ly = y[10] + h * (a[4] + tl * ny)
    lz = y[11] + h * (a[5] + tl * nz)
    r = 18 if euler_model else 19
    if lag:
        decay = exp(-h / p.tau_motor)
        c1, c2, c3, c4 = cmd[0], cmd[1], cmd[2], cmd[3]
        w1 = c1 + (y[r] - c1) * decay
        w2 = c2 + (y[r + 1] - c2) * decay
        w3 = c3 + (y[r + 2] - c3) * decay
        w4 = c4 + (y[r + 3] - c4) * decay
    else:
        w1, w2, w3, w4 = y[r], y[r + 1], y[r + 2], y[r + 3]
    # the new state built as two lists (not a copy of y written entry by entry: a compiled step's fewest objects)
    moved = [
        y[0] + h * vx,
        y[1] + h * vy,
        y[2] + h * vz,
        vx,
        vy,
        vz,
        y[6] + h * lx,
        y[7] + h * ly,
        y[8] + h * lz,
        lx,
        ly,
        lz,
    ]
    if euler_model:
        dphi, dtheta, dpsi = y[15] + h * a[6], y[16] + h * a[7], y[17] + h * a[8]
        return moved + [
            y[12] + h * dphi,
            y[13] + h * dtheta,
            y[14] + h * dpsi,
            dphi,
            dtheta,
            dpsi,
            w1,
            w2,
            w3,
            w4,
        ]
    wp, wq, wr = y[16] + h * a[6], y[17] + h * a[7], y[18] + h * a[8]
    qw, qx, qy, qz = y[12], y[13], y[14], y[15]
    hh = 0.5 * h
    d0, d1, d2, d3 = quaternion_rate(qw, qx, qy, qz, wp, wq, wr)
    qw, qx, qy, qz = unit_quaternion(qw + hh * d0, qx + hh * d1, qy + hh * d2, qz + hh * d3)
    return moved + [
        qw,
        qx,
        qy,
        qz,
        wp,
        wq,
        wr,
        w1,
        w2,
        w3,
        w4,
    ]


def semi_implicit_step(dyn: Dynamics, t: float, y: list[float], h: float) -> list[float]:
    """One symplectic-Euler step of length h (s) with the cable tension implicit along the cable."""
    p = dyn.p
    geo = cable_geometry(y)
    a = dyn.accelerations_at(t, y, geo, 0.0)  # every force but the cable's
    length, nx, ny, nz, ldot = geo
    T = 0.0
    if dyn.has_load and length > 0.0:
        T = implicit_tension(p, h, length, nx, ny, nz, ldot, a)
    cmd = dyn.rotor_cmd
    return semi_implicit_update(
        p, dyn.euler_model, y, a, h, T, nx, ny, nz, cmd is not None, _NO_CMD if cmd is None else cmd
    )


_NO_CMD = (0.0, 0.0, 0.0, 0.0)
Stepper = Callable[[Dynamics, float, list[float], float], list[float]]


def stepper(name: str) -> Stepper:
    """The step function of an integrator by name ('semi-implicit', 'rk4', 'euler')."""
    try:
        return {"semi-implicit": semi_implicit_step, "rk4": rk4_step, "euler": euler_step}[name]
    except KeyError:
        raise ValueError(f"unknown integrator {name!r}; choose one of {', '.join(INTEGRATORS)}") from None
