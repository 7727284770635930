"""The one interface every flight controller implements.

Internal frame: world x east, y north, z up (the paper's frame); body x forward, y left,
z up (FLU). Attitude is Z-Y-X Euler (psi yaw, theta pitch, phi roll), R = Rz Ry Rx.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from math import cos, sin

from mypy_extensions import mypyc_attr

from common.sensors import Measurement, Vec3


class Reference:
    """Desired trajectory point, world ENU, SI units.

    (A plain class, not a dataclass: compiled, its constructor is then native, where a dataclass's generated
    `__init__` runs in the interpreter; one is built every control step.)
    """

    __slots__ = ("pos", "vel", "acc", "yaw")

    def __init__(
        self,
        pos: Vec3,
        vel: Vec3 = (0.0, 0.0, 0.0),
        acc: Vec3 = (0.0, 0.0, 0.0),
        yaw: float = 0.0,
    ) -> None:
        self.pos = pos  #: m
        self.vel = vel  #: m/s
        self.acc = acc  #: m/s^2
        self.yaw = yaw  #: psi_d, rad

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Reference):
            return NotImplemented
        return (self.pos, self.vel, self.acc, self.yaw) == (other.pos, other.vel, other.acc, other.yaw)

    def __repr__(self) -> str:
        return f"Reference(pos={self.pos!r}, vel={self.vel!r}, acc={self.acc!r}, yaw={self.yaw!r})"


class Command:
    """Collective thrust along body z (N) and body torques about FLU axes (N m); a plain class (as Reference)."""

    __slots__ = ("thrust", "torque")

    def __init__(self, thrust: float, torque: Vec3) -> None:
        self.thrust = thrust
        self.torque = torque

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Command):
            return NotImplemented
        return (self.thrust, self.torque) == (other.thrust, other.torque)

    def __repr__(self) -> str:
        return f"Command(thrust={self.thrust!r}, torque={self.torque!r})"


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


#: what a law's kernel reads of the vehicle each step: x, y, z (m, world ENU), vx, vy, vz (m/s), phi, theta,
#: psi (rad, Euler), dphi, dtheta, dpsi (rad/s, the Euler angles' rates), alpha, beta (rad, swing); floats
#: for one vehicle, arrays (N,) in a batch
Sample = tuple[float, float, float, float, float, float, float, float, float, float, float, float, float, float]


@mypyc_attr(allow_interpreted_subclasses=True)
class FormulatedLaw(Controller):
    """A controller whose arithmetic is one dual-form kernel module (`common.numeric`), so that
    `autopilot.control.batch` runs the same source over N vehicles.

    The module `kernel` defines `step(constants, state, sample, has_swing, ref, dt) -> (thrust N,
    tau_x, tau_y, tau_z N m)` (sample: a `Sample`; its swing angles are used where has_swing),
    `new_state(constants)` and `estimates(constants, state) -> (force N, length m)`.
    Subclasses set the public attributes `constants` (a frozen dataclass, built once from the
    gains) and `state` (the kernel's mutable state).
    """

    kernel: str = ""  #: dotted name of the kernel module
    has_estimates: bool = True  #: False: estimates() is {} (the batch gives NaN)

    def step(self, s: Sample, has_swing: bool, ref: Reference, dt: float) -> tuple[float, float, float, float]:
        """The kernel's `step` on this controller's constants and state."""
        raise NotImplementedError

    def update(self, meas: Measurement, ref: Reference, dt: float) -> Command:
        """Advance the law by dt seconds: Euler rates from the gyro rates, then the kernel's step."""
        x, y, z = meas.pos
        vx, vy, vz = meas.vel
        phi, theta, psi = meas.euler
        wp, wq, wr = meas.rates
        cph, sph, cth = cos(phi), sin(phi), cos(theta)
        rq = wq * sph + wr * cph  # frames.euler_rates_from_body_rates, written out
        swing = meas.swing
        a, b, has_swing = (0.0, 0.0, False) if swing is None else (swing[0], swing[1], True)
        thrust, tx, ty, tz = self.step(
            (x, y, z, vx, vy, vz, phi, theta, psi, wp + rq * sin(theta) / cth, wq * cph - wr * sph, rq / cth, a, b),
            has_swing,
            ref,
            dt,
        )
        return Command(thrust, (tx, ty, tz))
