"""PID-LQR baseline (paper ref. [45]): PID on position, LQR on the linearised attitude.

The load mass is known (as the paper gives it to its baselines): the thrust carries
(M + m) g and the PID's wanted acceleration is applied to the whole mass. The PID acts on
the tracking error only (no acceleration feed-forward of the reference), as a PID does. No anti-swing
term: the load swings freely and is damped only through the cable damper and the motion.
"""
from __future__ import annotations

import math

from common.airframe import VehicleModel

from autopilot.control.attitude import tilt_from_direction
from autopilot.control.base import Command, Controller, Measurement, Reference
from autopilot.control.gains import merged
from autopilot.control.lqr_attitude import LqrAttitude, lqr_defaults
from autopilot.control.sliding import clip


def pid_lqr_defaults() -> dict[str, float]:
    """PID-LQR gains: position PID by pole placement (s + w)^3, attitude LQR weights, limits."""
    wxy, wz = 0.8, 1.5  # rad/s: triple closed-loop pole of the lumped mass at -w
    return {
        "PID_XY_P": 3.0 * wxy ** 2,  # 1/s^2
        "PID_XY_I": wxy ** 3,  # 1/s^3
        "PID_XY_D": 3.0 * wxy,  # 1/s
        "PID_Z_P": 3.0 * wz ** 2,
        "PID_Z_I": wz ** 3,
        "PID_Z_D": 3.0 * wz,
        "PID_I_MAX": 0.1,  # m s, limit of each error integral (anti-windup)
        "PID_TILT_MAX": 0.6,  # rad
        "PID_TQ_RP": 0.4,  # roll/pitch torque limit, fraction of the rotors' authority
        "PID_TQ_YAW": 0.3,  # yaw torque limit, fraction of the rotors' authority
        **lqr_defaults(),
    }


class PidLqrController(Controller):
    """PID position loop over an LQR attitude loop, load mass known."""

    name = "pid-lqr"

    def __init__(self, model: VehicleModel, gains: dict[str, float] | None = None) -> None:
        g = self.gains = merged(pid_lqr_defaults(), gains)
        self.mass, self.grav = model.airframe.M + model.payload.m, model.airframe.g
        self.thrust_max = model.airframe.max_thrust
        self.kxy = (g["PID_XY_P"], g["PID_XY_I"], g["PID_XY_D"])
        self.kz = (g["PID_Z_P"], g["PID_Z_I"], g["PID_Z_D"])
        self.i_max, self.tilt_max = g["PID_I_MAX"], g["PID_TILT_MAX"]
        self.att = LqrAttitude(model.airframe, g, g["PID_TQ_RP"], g["PID_TQ_YAW"])
        self.reset()

    def reset(self) -> None:
        """Zero the error integrals."""
        self.ix = self.iy = self.iz = 0.0

    def update(self, meas: Measurement, ref: Reference, dt: float) -> Command:
        """PID wanted acceleration -> thrust and tilt; LQR torques for the tilt."""
        (x, y, z), (vx, vy, vz) = meas.pos, meas.vel
        ex, ey, ez = ref.pos[0] - x, ref.pos[1] - y, ref.pos[2] - z
        im = self.i_max
        self.ix, self.iy, self.iz = clip(self.ix + ex * dt, im), clip(self.iy + ey * dt, im), clip(self.iz + ez * dt, im)
        p, i, d = self.kxy
        ax = p * ex + i * self.ix + d * (ref.vel[0] - vx)
        ay = p * ey + i * self.iy + d * (ref.vel[1] - vy)
        p, i, d = self.kz
        az = p * ez + i * self.iz + d * (ref.vel[2] - vz)
        phi, theta, _ = meas.euler
        cc = max(math.cos(phi) * math.cos(theta), 0.5)
        uz = min(max(self.mass * (self.grav + az) / cc, 0.0), self.thrust_max)
        us = max(uz, 1e-3)
        phi_d, theta_d = tilt_from_direction(self.mass * ax / us, self.mass * ay / us, meas.euler[2], self.tilt_max)
        return Command(uz, self.att.torque(meas.euler, meas.rates, phi_d, theta_d, ref.yaw))


def make_pid_lqr(model: VehicleModel, gains: dict[str, float] | None = None) -> PidLqrController:
    """The PID-LQR baseline."""
    return PidLqrController(model, gains)
