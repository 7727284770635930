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


class RateObserver:
    """Estimates a signal's rate from its samples; time enters only through dt."""

    __slots__ = ("w0", "zeta", "x", "v", "acc", "_started", "_w0w0", "_zw2")

    def __init__(self, w0: float = 40.0, zeta: float = 1.0) -> None:
        self.w0 = w0
        self.zeta = zeta
        self._w0w0, self._zw2 = w0 * w0, 2.0 * zeta * w0
        self.reset()

    def reset(self) -> None:
        """Forget the state; the next sample initialises it with zero rate."""
        self.x = 0.0
        self.v = 0.0
        self.acc = 0.0  #: v_hat_dot = w0^2 (y - x_hat): the second derivative, filtered alike
        self._started = False

    def update(self, y: float, dt: float) -> float:
        """Feed one sample y taken dt seconds after the previous; returns the rate (the value is `x`)."""
        if not self._started:
            self.x, self.v, self._started = y, 0.0, True
            return 0.0
        r = y - self.x
        self.acc = acc = self._w0w0 * r
        # semi-implicit Euler: stable for w0 dt < 1 (w0 = 40 rad/s at dt = 1 ms gives 0.04)
        self.v = v = self.v + acc * dt
        self.x += (v + self._zw2 * r) * dt
        return v
