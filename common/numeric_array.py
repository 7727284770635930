"""The helpers of `common.numeric` over numpy arrays (vehicles on the last axis): what a
dual-form module's array form (`common.numeric.array_form`) calls."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

select = np.where
maximum = np.maximum
minimum = np.minimum
power = np.power
sqrt = np.sqrt
sin = np.sin
cos = np.cos
asin = np.arcsin
atan2 = np.arctan2
hypot = np.hypot
exp = np.exp
zeros_like = np.zeros_like

ArrayOrFloat = NDArray[np.float64] | float


def anywhere(cond: NDArray[np.bool_] | bool) -> bool:
    """Whether cond holds for any vehicle."""
    return bool(np.any(cond))


def clamp(x: NDArray[np.float64], lo: ArrayOrFloat, hi: ArrayOrFloat) -> NDArray[np.float64]:
    """x limited to [lo, hi]: min(max(x, lo), hi)."""
    return np.minimum(np.maximum(x, lo), hi)


def safe_div(a: ArrayOrFloat, b: ArrayOrFloat) -> NDArray[np.float64]:
    """a / b, and 0 where b == 0."""
    if b.all() if isinstance(b, np.ndarray) else b != 0.0:  # the common case: one division, no selection
        return np.divide(a, b)
    nonzero = np.not_equal(b, 0.0)
    return np.where(nonzero, a / np.where(nonzero, b, 1.0), 0.0)


def power_pos(x: NDArray[np.float64], a: ArrayOrFloat) -> NDArray[np.float64]:
    """x ** a for x >= 0 and a > 0 as exp(a log x), 0 at x = 0 (log 0 = -inf, exp(-inf) = 0), as the scalar form."""
    if not isinstance(x, np.ndarray):  # a scalar x
        with np.errstate(divide="ignore"):
            return np.exp(a * np.log(x))
    if x.all():  # no zero: log needs no warning suppressed
        out = np.log(x)
    else:
        with np.errstate(divide="ignore"):
            out = np.log(x)
    np.multiply(a, out, out=out)
    return np.exp(out, out=out)


def add_scaled(y: NDArray[np.float64], h: float, k: NDArray[np.float64]) -> NDArray[np.float64]:
    """y + h k over states of shape (rows, N)."""
    return y + h * k
