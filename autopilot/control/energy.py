"""Energy-based baseline (after the paper's ref. [39]): passivity-based position control on an
energy storage function of the quadrotor-load system, with the swing coupled in through the
load's offset, and an adaptive estimate of the total mass. See docs/energy_controller.md.

Horizontal: the coupled signal xi = p_xy + lambda L n_xy, with L n = p - p_load the cable
vector (L n_xy = L (sin a cos b, sin b)), is driven by the virtual force
F = m_hat a_d - kp (xi - p_d) - kd (xi_dot - v_d); lambda = 0 is the plain passivity (PD)
law whose storage function is the system's mechanical energy plus kp |e|^2 / 2.
Vertical: sigma = e_z_dot + lz e_z, thrust (m_hat (g + z_ddot_d + lz e_z_dot) + kz sigma)
/ (cos phi cos theta), mass adaptation m_hat_dot = gamma sigma (g + z_ddot_d + lz e_z_dot).
Attitude: the LQR loop. Swing rates from the RateObserver, like every law here.
"""
from __future__ import annotations

import math

from common.airframe import VehicleModel

from autopilot.control.attitude import tilt_from_direction
from autopilot.control.base import Command, Controller, Measurement, Reference
from autopilot.control.gains import merged
from autopilot.control.lqr_attitude import LqrAttitude, lqr_defaults
from autopilot.control.observer import RateObserver


def energy_defaults() -> dict[str, float]:
    """Energy-based gains: PD on the coupled signal, altitude surface, adaptation, limits, LQR."""
    return {
        "ENG_KP": 6.0,  # N/m   (lumped 2.5 kg: 1.55 rad/s; case 1 rises as fast as NFTSMC)
        "ENG_KD": 7.7,  # N s/m (damping ratio 1)
        "ENG_LAMBDA": 0.0,  # weight of the cable vector in the coupled signal (0: plain passivity law)
        "ENG_Z_LAM": 1.5,  # 1/s, altitude surface slope
        "ENG_Z_K": 6.0,  # N s/m, altitude surface gain
        "ENG_GAMMA": 0.5,  # kg s^2/m^2, adaptation gain of the total mass
        "ENG_TILT_MAX": 0.6,  # rad
        "ENG_OBS_W0": 40.0,  # rad/s, swing-rate observer bandwidth
        "ENG_TQ_RP": 0.4,  # roll/pitch torque limit, fraction of the rotors' authority
        "ENG_TQ_YAW": 0.3,  # yaw torque limit, fraction of the rotors' authority
        **lqr_defaults(),
    }


class EnergyController(Controller):
    """Passivity / energy-coupling horizontal law, adaptive-mass altitude law, LQR attitude."""

    name = "energy"

    def __init__(self, model: VehicleModel, gains: dict[str, float] | None = None) -> None:
        g = self.gains = merged(energy_defaults(), gains)
        self.M, self.L0, self.kc, self.grav = model.airframe.M, model.payload.L0, model.payload.k, model.airframe.g
        self.thrust_max = model.airframe.max_thrust
        self.kp, self.kd, self.lam = g["ENG_KP"], g["ENG_KD"], g["ENG_LAMBDA"]
        self.lz, self.kz, self.gamma = g["ENG_Z_LAM"], g["ENG_Z_K"], g["ENG_GAMMA"]
        self.tilt_max = g["ENG_TILT_MAX"]
        self.att = LqrAttitude(model.airframe, g, g["ENG_TQ_RP"], g["ENG_TQ_YAW"])
        self._obs_a, self._obs_b = RateObserver(g["ENG_OBS_W0"]), RateObserver(g["ENG_OBS_W0"])
        self.reset()

    def reset(self) -> None:
        """Total-mass estimate back to the quadrotor's own mass; observers cleared."""
        self.m_hat = self.M
        self._obs_a.reset()
        self._obs_b.reset()

    def estimates(self) -> dict[str, float]:
        """Static cable force (N) and length (m) implied by the estimated load mass."""
        force = max(self.m_hat - self.M, 0.0) * self.grav
        return {"cable_force": force, "cable_length": self.L0 + force / self.kc}

    def update(self, meas: Measurement, ref: Reference, dt: float) -> Command:
        """One step: thrust (N) and body torques (N m)."""
        (x, y, z), (vx, vy, vz) = meas.pos, meas.vel
        m_hat, grav = self.m_hat, self.grav
        ez, ezd = ref.pos[2] - z, ref.vel[2] - vz
        sigma = ezd + self.lz * ez
        yz = grav + ref.acc[2] + self.lz * ezd
        phi, theta, _ = meas.euler
        cc = max(math.cos(phi) * math.cos(theta), 0.5)
        uz = min(max((m_hat * yz + self.kz * sigma) / cc, 0.0), self.thrust_max)
        self.m_hat = max(m_hat + self.gamma * sigma * yz * dt, 0.5 * self.M)

        cx, cy, cvx, cvy = x, y, vx, vy
        if meas.swing is not None:
            a, b = meas.swing
            da = self._obs_a.update(a, dt)
            db = self._obs_b.update(b, dt)
            L = self.L0 + max(m_hat - self.M, 0.0) * grav / self.kc
            ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
            lam = self.lam * L
            cx += lam * sa * cb
            cy += lam * sb
            cvx += lam * (ca * cb * da - sa * sb * db)
            cvy += lam * cb * db
        fx = m_hat * ref.acc[0] - self.kp * (cx - ref.pos[0]) - self.kd * (cvx - ref.vel[0])
        fy = m_hat * ref.acc[1] - self.kp * (cy - ref.pos[1]) - self.kd * (cvy - ref.vel[1])
        us = max(uz, 1e-3)
        phi_d, theta_d = tilt_from_direction(fx / us, fy / us, meas.euler[2], self.tilt_max)
        return Command(uz, self.att.torque(meas.euler, meas.rates, phi_d, theta_d, ref.yaw))


def make_energy(model: VehicleModel, gains: dict[str, float] | None = None) -> EnergyController:
    """The energy-based baseline."""
    return EnergyController(model, gains)
