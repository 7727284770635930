"""Disturbances: wind with gusts (acting through the drag terms) and scripted pulses on the load."""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from math import tau

from common.numeric import cos, sin

DUAL_FORM = True
Vec3 = tuple[float, float, float]

_GUST_FREQS = (0.31, 0.83, 1.9)  # gust component frequencies, Hz
_F0, _F1, _F2 = _GUST_FREQS
GUST_SCALE = len(_GUST_FREQS) ** 0.5  #: the gust amplitude is shared by the components: gust / GUST_SCALE each


def gust_axis(mean: float, scale: float, ph0: float, ph1: float, ph2: float, t: float) -> float:
    """Wind along one axis at time t (s), m/s: mean + scale (sum of the gust components of phases ph0..ph2)."""
    return mean + scale * (sin(tau * _F0 * t + ph0) + sin(tau * _F1 * t + ph1) + sin(tau * _F2 * t + ph2))


def swing_pulse_force(
    alpha_acc: float, beta_acc: float, alpha: float, beta: float, length: float, m: float
) -> tuple[float, float, float]:
    """Force -m L (cos b alpha_acc e_alpha + beta_acc e_beta) on a load (N, world ENU) that adds
    alpha_acc, beta_acc (rad/s^2) to the swing accelerations at swing (alpha, beta) rad, cable L m."""
    ca, sa, cb, sb = cos(alpha), sin(alpha), cos(beta), sin(beta)
    fa, fb = -m * length * cb * alpha_acc, -m * length * beta_acc
    return fa * ca - fb * sa * sb, fb * cb, -fa * sa - fb * ca * sb


@dataclass(frozen=True)
class Wind:
    """Wind velocity (world ENU, m/s): a constant mean plus smooth gusts of about `gust` m/s."""

    mean: Vec3 = (0.0, 0.0, 0.0)  #: m/s, world ENU
    gust: float = 0.0  #: gust amplitude per axis, m/s (0: steady wind)
    seed: int = 0  #: draws the gust phases
    _phases: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        rng = random.Random(self.seed)
        object.__setattr__(self, "_phases", tuple(tuple(rng.uniform(0.0, tau) for _ in _GUST_FREQS) for _ in range(3)))

    def at(self, t: float) -> Vec3:
        """Wind velocity at time t (s), world ENU, m/s."""
        if self.gust == 0.0:
            return self.mean
        scale, ph = self.gust / GUST_SCALE, self._phases
        return (
            gust_axis(self.mean[0], scale, ph[0][0], ph[0][1], ph[0][2], t),
            gust_axis(self.mean[1], scale, ph[1][0], ph[1][1], ph[1][2], t),
            gust_axis(self.mean[2], scale, ph[2][0], ph[2][1], ph[2][2], t),
        )


@dataclass(frozen=True, slots=True)
class ForcePulse:
    """A constant force on the load (world ENU, N) from `start` for `duration` seconds."""

    start: float  #: s
    duration: float  #: s
    force: Vec3  #: N, world ENU

    def force_on_load(self, t: float, alpha: float, beta: float, length: float, m: float) -> Vec3 | None:
        """Force on the load at time t (N, world ENU), or None outside the pulse."""
        return self.force if self.start <= t < self.start + self.duration else None


@dataclass(frozen=True, slots=True)
class SwingPulse:
    """A push on the load that adds `alpha_acc`, `beta_acc` (rad/s^2) to the swing accelerations."""

    start: float  #: s
    duration: float  #: s
    alpha_acc: float  #: rad/s^2
    beta_acc: float  #: rad/s^2

    def force_on_load(self, t: float, alpha: float, beta: float, length: float, m: float) -> Vec3 | None:
        """Force -m L (cos b alpha_acc e_alpha + beta_acc e_beta) on the load (N, world ENU), or None.

        A force along +e_alpha on the load moves it towards +x, which lowers alpha: hence the minus.
        """
        if not self.start <= t < self.start + self.duration:
            return None
        return swing_pulse_force(self.alpha_acc, self.beta_acc, alpha, beta, length, m)


Pulse = ForcePulse | SwingPulse
