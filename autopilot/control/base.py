"""The one interface every flight controller implements.

Internal frame: world x east, y north, z up (the paper's frame); body x forward, y left,
z up (FLU). Attitude is Z-Y-X Euler (psi yaw, theta pitch, phi roll), R = Rz Ry Rx.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from mypy_extensions import mypyc_attr

from common.sensors import Measurement, Vec3

@dataclass(slots=True)
class Reference:
    """Desired trajectory point, world ENU, SI units."""

    pos: Vec3  #: m
    vel: Vec3 = (0.0, 0.0, 0.0)  #: m/s
    acc: Vec3 = (0.0, 0.0, 0.0)  #: m/s^2
    yaw: float = 0.0  #: psi_d, rad


@dataclass(slots=True)
class Command:
    """Collective thrust along body z (N) and body torques about FLU axes (N m)."""

    thrust: float
    torque: Vec3


@mypyc_attr(allow_interpreted_subclasses=True)  # a law of one's own need not be compiled
class Controller(ABC):
    """A flight controller: measurement and reference in, thrust and torques out."""

    name: str = ""

    @abstractmethod
    def reset(self) -> None:
        """Forget all internal state (integrators, estimates, filters)."""

    @abstractmethod
    def update(self, meas: Measurement, ref: Reference, dt: float) -> Command:
        """Advance the controller by dt seconds and return the command to apply."""

    def estimates(self) -> dict[str, float]:
        """Online estimates: 'cable_force' (N) and 'cable_length' (m) where the law has them."""
        return {}
