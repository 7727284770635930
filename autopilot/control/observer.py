"""Rate observer for a measured angle or length: what a real cable-angle sensor needs.

A second-order linear observer (critically damped high-gain tracking differentiator)

    x_hat_dot  = v_hat + 2 zeta w0 (y - x_hat)
    v_hat_dot  = w0^2 (y - x_hat)

takes the measurement y only and gives the filtered value x_hat and rate v_hat. Its
transfer function from y to v_hat is s w0^2 / (s^2 + 2 zeta w0 s + w0^2): a derivative
below w0 with a second-order roll-off above it. The default w0 = 40 rad/s is ten times the
pendulum frequency of the load (about 3.6 rad/s), so the rate lags by about 2 zeta / w0 = 50 ms
at most, while sensor noise above 40 rad/s is rejected at 40 dB/decade. `acc` after an update
is v_hat_dot = w0^2 (y - x_hat), the second derivative through the same filter (used on the
smooth swing reference, not on measurements); `x` is the filtered value.
"""

from __future__ import annotations

from dataclasses import dataclass

from common.numeric import anywhere, select, zeros_like

DUAL_FORM = True


@dataclass(frozen=True, slots=True)
class ObserverGains:
    """Constants of one observer: w0^2 (rad^2/s^2) and 2 zeta w0 (rad/s)."""

    w0w0: float
    zw2: float


def observer_gains(w0: float, zeta: float = 1.0) -> ObserverGains:
    """The constants of an observer of bandwidth w0 (rad/s) and damping zeta."""
    return ObserverGains(w0 * w0, 2.0 * zeta * w0)


class ObserverState:
    """Filtered value x, rate v, second derivative acc, and started (1.0 once a sample was fed)."""

    __slots__ = ("x", "v", "acc", "started")

    def __init__(self, like: float) -> None:
        """A cleared observer; `like` gives the shape (a float, or an array over vehicles)."""
        self.x = zeros_like(like)
        self.v = zeros_like(like)
        self.acc = zeros_like(like)
        self.started = zeros_like(like)


def observe(c: ObserverGains, o: ObserverState, y: float, dt: float, active: bool, drive: float = 0.0) -> float:
    """Feed sample y taken dt seconds after the previous, where `active` holds; returns the rate.

    `drive` is a model's second derivative of the signal (0: none, the tracking differentiator):
    v_hat_dot = drive + w0^2 (y - x_hat), so the correction only has to carry the model's error
    and w0 can be lower (less noise) for the same lag. The first sample sets x = y with zero rate;
    semi-implicit Euler after (stable for w0 dt < 1: w0 = 40 rad/s at dt = 1 ms gives 0.04).
    """
    return observe_with(c.w0w0, c.zw2, o, y, dt, active, drive)


def observe_with(
    w0w0: float, zw2: float, o: ObserverState, y: float, dt: float, active: bool, drive: float = 0.0
) -> float:
    """`observe` with the gains given as values, w0^2 (rad^2/s^2) and 2 zeta w0 (rad/s): for a bandwidth
    that changes from step to step (no ObserverGains built each step)."""
    r = y - o.x
    acc = drive + w0w0 * r
    v = o.v + acc * dt
    x = o.x + (v + zw2 * r) * dt
    x_old, v_old, acc_old = o.x, o.v, o.acc
    o.x, o.v, o.acc = x, v, acc
    # where it is not running (inactive, or before its first sample) it keeps its state, or starts from y
    # (active compared as a float: compiled, a bool's comparison with a float would be generic)
    if anywhere((o.started < 0.5) | (select(active, 1.0, 0.0) < 0.5)):
        run = active & (o.started > 0.5)
        o.x = select(run, x, select(active, y, x_old))
        o.v = select(run, v, v_old)
        o.acc = select(run, acc, acc_old)
        o.started = select(active, 1.0, o.started)
    return o.v


class RateObserver:
    """Estimates a signal's rate from its samples; time enters only through dt."""

    __slots__ = ("w0", "zeta", "c", "s")

    def __init__(self, w0: float = 40.0, zeta: float = 1.0) -> None:
        self.w0 = w0
        self.zeta = zeta
        self.c = observer_gains(w0, zeta)
        self.s = ObserverState(0.0)

    def reset(self) -> None:
        """Forget the state; the next sample initialises it with zero rate."""
        self.s = ObserverState(0.0)

    @property
    def x(self) -> float:
        """Filtered value."""
        return self.s.x

    @property
    def acc(self) -> float:
        """v_hat_dot = w0^2 (y - x_hat): the second derivative, filtered alike."""
        return self.s.acc

    def update(self, y: float, dt: float) -> float:
        """Feed one sample y taken dt seconds after the previous; returns the rate (the value is `x`)."""
        return observe(self.c, self.s, y, dt, True)
