"""Disturbances: wind with gusts (acting through the drag terms) and scripted pulses on the load."""
from __future__ import annotations

import random
from dataclasses import dataclass, field
from math import cos, sin, tau

Vec3 = tuple[float, float, float]

_GUST_FREQS = (0.31, 0.83, 1.9)  # gust component frequencies, Hz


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
        scale = self.gust / len(_GUST_FREQS) ** 0.5
        return tuple(
            self.mean[i] + scale * sum(sin(tau * f * t + ph) for f, ph in zip(_GUST_FREQS, self._phases[i]))
            for i in range(3)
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
        ca, sa, cb, sb = cos(alpha), sin(alpha), cos(beta), sin(beta)
        fa, fb = -m * length * cb * self.alpha_acc, -m * length * self.beta_acc
        return (fa * ca - fb * sa * sb, fb * cb, -fa * sa - fb * ca * sb)


Pulse = ForcePulse | SwingPulse
