"""Figures of merit of a recorded run (the paper's Tables 4 to 13), from a Trace.

- overshoot (m) per axis: for a move to a set point, the largest excursion beyond the
  target in the direction of travel; for holding a set point (case 2), the largest
  deviation from it; None when tracking a trajectory.
- maximum swing (deg) per angle: max |alpha|, max |beta|; in case 2 only after the first
  zero crossing of that angle (the release itself is not a swing the controller caused).
- adjusting time (s), judged on kinetic energy as the paper does: the last time the
  kinetic energy of the quadrotor (position), of the load (swing) or of both (system)
  exceeds ENERGY_THRESHOLD_J; None when it still exceeds it at the end or for tracking.
- cable force and length: the controller's estimates and the plant's truth at the
  scenario's estimate time (15 s, or 10 s in case 3 as in Table 13).
- phase lag (s) of x and y behind the reference in case 3, from a least-squares fit of
  a sin t + b cos t + c + d t to each over t in [5, 15] s.
"""
from __future__ import annotations

import math

import numpy as np

from qspse.simulate import Trace

#: kinetic-energy threshold of the "adjusting time", J (quadrotor of 2 kg: 3.2 cm/s)
ENERGY_THRESHOLD_J = 1e-3
PHASE_WINDOW_S = (5.0, 15.0)
HOLD_FROM_S = 10.0


def overshoot(tr: Trace, axis: str) -> float | None:
    """Overshoot of one position axis ('x', 'y', 'z'), m; None for tracking scenarios."""
    target = tr.scenario.target
    if target is None:
        return None
    x = tr[axis]
    xd = target["xyz".index(axis)]
    span = xd - x[0]
    if abs(span) < 1e-9:
        return float(np.max(np.abs(x - xd)))
    return float(max(0.0, np.max((x - xd) * math.copysign(1.0, span))))


def max_swing_deg(tr: Trace, angle: str) -> float | None:
    """Largest |alpha| or |beta|, deg (after the first zero crossing when the load is released)."""
    if not tr.scenario.params.has_load:
        return None
    a = tr[angle]
    if tr.scenario.swing_after_release:
        crossed = np.nonzero(np.sign(a) != np.sign(a[0]))[0]
        a = a[crossed[0]:] if crossed.size else a[-1:]
    return float(np.degrees(np.max(np.abs(a))))


def adjusting_time(tr: Trace, column: str, threshold: float = ENERGY_THRESHOLD_J) -> float | None:
    """Last time (s) the kinetic energy in `column` exceeds the threshold; None if never settled."""
    if tr.scenario.target is None:
        return None
    e = tr[column]
    above = np.nonzero(e > threshold)[0]
    if above.size == 0:
        return 0.0
    if above[-1] == len(e) - 1:
        return None
    return float(tr["t"][above[-1] + 1])


def value_at(tr: Trace, column: str, t: float) -> float | None:
    """A column's value at time t (s); None where it is not a number."""
    v = float(tr[column][int(np.argmin(np.abs(tr["t"] - t)))])
    return None if math.isnan(v) else v


def phase_lag_s(tr: Trace, axis: str, omega: float = 1.0) -> float | None:
    """Time by which position axis lags its reference at frequency omega (rad/s); None if no sine."""
    if tr.scenario.target is not None:
        return None
    t = tr["t"]
    sel = (t >= PHASE_WINDOW_S[0]) & (t <= PHASE_WINDOW_S[1])
    basis = np.column_stack([np.sin(omega * t[sel]), np.cos(omega * t[sel]), np.ones(sel.sum()), t[sel]])

    def phase(y: np.ndarray) -> float:
        a, b, _, _ = np.linalg.lstsq(basis, y[sel], rcond=None)[0]
        return math.atan2(b, a)

    d = phase(tr[f"{axis}_ref"]) - phase(tr[axis])
    return float(((d + math.pi) % (2.0 * math.pi) - math.pi) / omega)


def hold_error_m(tr: Trace, since: float = HOLD_FROM_S) -> float | None:
    """Largest distance (m) from the reference after `since` seconds; None when no sample is that late."""
    sel = tr["t"] >= since
    if not np.any(sel):
        return None
    d = np.stack([tr[a][sel] - tr[f"{a}_ref"][sel] for a in "xyz"])
    return float(np.max(np.sqrt(np.sum(d * d, axis=0))))


def summary(tr: Trace) -> dict:
    """All figures of one run, in the JSON shape of `qspse case --json` (None where n/a)."""
    sc = tr.scenario
    load = sc.params.has_load
    te = sc.estimate_time

    def est(column_est: str, column_true: str) -> dict:
        return {"estimated": value_at(tr, column_est, te), "actual": value_at(tr, column_true, te) if load else None}

    return {
        "case": int(sc.key) if sc.key.isdigit() else sc.key,
        "controller": tr.controller,
        "overshoot_m": {a: overshoot(tr, a) for a in "xyz"},
        "max_swing_deg": {a: max_swing_deg(tr, a) for a in ("alpha", "beta")},
        "cable_force_N": est("force_est", "tension"),
        "cable_length_m": est("length_est", "cable_length"),
        "adjusting_time_s": {"position": adjusting_time(tr, "ke_quad"),
                             "swing": adjusting_time(tr, "ke_load") if load else None,
                             "system": adjusting_time(tr, "ke_total")},
        "phase_lag_s": {a: phase_lag_s(tr, a) for a in "xy"},
    }


def rise_time_s(tr: Trace, fraction: float = 0.9) -> float | None:
    """First time (s) the distance to a set point falls below (1 - fraction) of its initial value."""
    if tr.scenario.target is None:
        return None
    d = np.sqrt(sum((tr[a] - tr.scenario.target[i]) ** 2 for i, a in enumerate("xyz")))
    if d[0] < 1e-9:
        return None
    below = np.nonzero(d <= (1.0 - fraction) * d[0])[0]
    return float(tr["t"][below[0]]) if below.size else None


def extras(tr: Trace) -> dict:
    """Figures beyond the paper's tables: hold error after 10 s (m), 90 % rise time (s), threshold (J)."""
    return {"hold_error_m": hold_error_m(tr) if tr.scenario.target is not None else None,
            "rise_time_s": rise_time_s(tr), "energy_threshold_J": ENERGY_THRESHOLD_J}
