"""Attitude loop by LQR on the linearised Euler dynamics (shared by the PID-LQR and energy laws).

Near hover each axis is a double integrator `I angle_ddot = torque`; per axis the state is
(angle error, angle rate), the cost is integral of q_ang e^2 + q_rate e_dot^2 + r torque^2,
and the gain K = R^-1 B^T P comes from the continuous algebraic Riccati equation solved for
the vehicle's own inertia, never typed in.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import solve_continuous_are
from common.frames import euler_rates_from_body_rates, wrap_pi
from common.airframe import Airframe

from autopilot.control.attitude import clip_torque, torque_limits
from autopilot.control.base import Vec3


def lqr_defaults() -> dict[str, float]:
    """LQR weights: roll and pitch (LQR_Q_ANG, LQR_Q_RATE), yaw (LQR_YAW_Q_*, softer: the yaw
    torque limit allows only 2.65 rad/s^2, and the roll/pitch weights make a 3 rad yaw step a
    limit cycle against it), and the torque weight LQR_R."""
    return {
        "LQR_Q_ANG": 400.0,  # 1/rad^2
        "LQR_Q_RATE": 1.0,  # s^2/rad^2
        "LQR_YAW_Q_ANG": 0.1,  # 1/rad^2
        "LQR_YAW_Q_RATE": 0.03,  # s^2/rad^2
        "LQR_R": 1.0,  # 1/(N m)^2
    }


def lqr_axis_gain(inertia: float, q_ang: float, q_rate: float, r: float) -> tuple[float, float]:
    """LQR gains (k_angle N m/rad, k_rate N m s/rad) of one double-integrator axis of inertia kg m^2."""
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0 / inertia]])
    p = solve_continuous_are(a, b, np.diag([q_ang, q_rate]), np.array([[r]]))
    k = (b.T @ p) / r
    return float(k[0, 0]), float(k[0, 1])


class LqrAttitude:
    """Torques (N m, body FLU) that hold a desired (phi, theta, psi) by per-axis LQR."""

    def __init__(self, airframe: Airframe, gains: dict[str, float], frac_rp: float, frac_yaw: float) -> None:
        """gains: the LQR_* weights of lqr_defaults(); torque limits as fractions of the rotors' authority."""
        self.I = (airframe.Ixx, airframe.Iyy, airframe.Izz)
        self.rp_max, self.yaw_max = torque_limits(airframe, frac_rp, frac_yaw)
        q, qy, r = (gains["LQR_Q_ANG"], gains["LQR_Q_RATE"]), (gains["LQR_YAW_Q_ANG"], gains["LQR_YAW_Q_RATE"]), gains["LQR_R"]
        self.k = (lqr_axis_gain(airframe.Ixx, *q, r), lqr_axis_gain(airframe.Iyy, *q, r), lqr_axis_gain(airframe.Izz, *qy, r))

    def torque(self, euler: Vec3, rates: Vec3, phi_d: float, theta_d: float, psi_d: float) -> Vec3:
        """LQR torque for the attitude error plus cancellation of the Euler cross-coupling, clipped."""
        dphi, dtheta, dpsi = euler_rates_from_body_rates(euler, rates)
        ixx, iyy, izz = self.I
        (k1, k2), (k3, k4), (k5, k6) = self.k
        return clip_torque(k1 * (phi_d - euler[0]) - k2 * dphi - dtheta * dpsi * (iyy - izz),
                           k3 * (theta_d - euler[1]) - k4 * dtheta - dphi * dpsi * (izz - ixx),
                           k5 * wrap_pi(psi_d - euler[2]) - k6 * dpsi - dphi * dtheta * (ixx - iyy),
                           self.rp_max, self.yaw_max)
