"""The paper's controller (NFTSMC) and the conventional linear sliding-mode baseline (LSMC).

Both share one structure (paper section 3, signs as re-derived in MODEL.md section 4):
attitude loop; altitude loop with the adaptive vertical cable-force estimate T_z_hat and
the switching adaptation gain; horizontal loop compensating the estimated horizontal cable
force; anti-swing loop whose virtual inputs are coupled into the horizontal command
(v = u_xy + NFT_SW_CPL * u_swing); desired roll and pitch from v. They differ only in the
sliding surface of every channel: terminal `s = e + c1 sig(e)^mu1 + c2 sig(e_dot)^mu2`
(NFTSMC) or linear `s = e_dot + lambda e` (LSMC). The load mass is never used; swing rates
come from the measured swing angles through `RateObserver`.
"""
from __future__ import annotations

import math
from typing import Callable
from common.frames import wrap_pi
from common.airframe import VehicleModel

from autopilot.control.attitude import clip_torque, tilt_from_direction, torque_limits
from autopilot.control.base import Command, Controller, Measurement, Reference
from autopilot.control.gains import LINEAR_FIELDS, NFT_FIELDS, channel_gains, channel_table, merged
from autopilot.control.observer import RateObserver
from autopilot.control.sliding import ChannelGains, ChannelLaw, LinearChannel, NftChannel

CHANNELS = ("XY", "Z", "ATT", "YAW", "SWA", "SWB")


def _common(prefix: str, ad_floor: float, tilt_max: float) -> dict[str, float]:
    """Gains shared by both surfaces: adaptation (paper Table 3), limits, observer, coupling."""
    return {
        f"{prefix}_ETA1": 8.0,  # adaptation gain while |v_z| > v0
        f"{prefix}_ETA2": 50.0,  # adaptation gain while |v_z| <= v0
        f"{prefix}_V0": 0.5,  # m/s, switching speed
        f"{prefix}_AD_FLOOR": ad_floor,  # lower bound on the adaptation factor ds/de_dot (0: the paper's law)
        f"{prefix}_TILT_MAX": tilt_max,  # rad, limit on the commanded tilt
        f"{prefix}_TQ_RP": 0.4,  # roll/pitch torque limit, fraction of the rotors' authority
        f"{prefix}_TQ_YAW": 0.3,  # yaw torque limit, fraction of the rotors' authority
        f"{prefix}_OBS_W0": 40.0,  # rad/s, bandwidth of the swing-rate observer
        f"{prefix}_SW_W0": 10.0,  # rad/s, bandwidth of the swing reference's rate/acceleration observer
        f"{prefix}_SW_CPL": 1.0,  # coupling v = u_xy + CPL u_swing (MODEL.md: +1 damps)
        f"{prefix}_SW_FF": 1.0,  # swing reference: 0 the paper's alpha_d = beta_d = 0, 1 the steady swing of ref.acc
    }


def nftsmc_defaults() -> dict[str, float]:
    """NFTSMC gains: paper Tables 2 and 3; k_z = 4, the boundary layers, attitude gains and the
    adaptation floor chosen here (docs/controllers.md)."""
    mu1, mu2 = 9.0 / 7.0, 11.0 / 7.0
    rows = {
        "XY": (0.2, 1.5, 1.5, 0.1, 0.2),
        "Z": (0.5, 0.85, 4.0, 0.1, 0.02),
        "ATT": (10.0, 0.2, 400.0, 10.0, 0.05),
        "YAW": (5.0, 2.0, 20.0, 2.0, 0.05),
        "SWA": (0.5, 1.5, 2.0, 0.1, 0.05),
        "SWB": (0.5, 1.5, 2.1, 0.1, 0.05),
    }
    out: dict[str, float] = {}
    for ch, (c1, c2, k, eps, delta) in rows.items():
        out.update(channel_table(f"NFT_{ch}", NFT_FIELDS, c1=c1, c2=c2, k=k, eps=eps,
                                 mu1=mu1, mu2=mu2, delta=delta))
    out.update(_common("NFT", 0.3, 0.25))
    return out


def lsmc_defaults() -> dict[str, float]:
    """Linear SMC gains (lambda, k, eps, Delta per channel), chosen for the paper's scenarios."""
    rows = {
        "XY": (1.0, 1.5, 0.1, 0.05),
        "Z": (1.5, 2.0, 0.1, 0.05),
        "ATT": (20.0, 20.0, 5.0, 0.05),
        "YAW": (2.0, 10.0, 2.0, 0.05),
        "SWA": (1.0, 2.0, 0.1, 0.05),
        "SWB": (1.0, 2.1, 0.1, 0.05),
    }
    out: dict[str, float] = {}
    for ch, (lam, k, eps, delta) in rows.items():
        out.update(channel_table(f"LSM_{ch}", LINEAR_FIELDS, c1=lam, k=k, eps=eps, delta=delta))
    out.update(_common("LSM", 0.0, 0.6))
    return out


def steady_swing(ax: float, ay: float, az: float, g: float) -> tuple[float, float]:
    """Swing angles (alpha, beta), rad, of a load carried at constant acceleration (ax, ay, az) m/s^2:
    the cable then lies along a + g e3."""
    nz = az + g
    return math.atan2(ax, nz), math.atan2(ay, math.hypot(ax, nz))


class SlidingModeController(Controller):
    """Adaptive sliding-mode controller with anti-swing coupling (NFTSMC or linear surface)."""

    # slots: more than 30 instance attributes would leave CPython's fast (shared-key) attribute path
    __slots__ = ("law", "M", "L0", "kc", "g", "Ixx", "Iyy", "Izz", "thrust_max", "gains",
                 "gx", "gz", "gatt", "gyaw", "ga", "gb", "_lx", "_lz", "_latt", "_lyaw", "_la", "_lb",
                 "eta1", "eta2", "v0", "ad_floor", "sw_ff", "tilt_max", "cpl", "tq_rp", "tq_yaw",
                 "_obs_a", "_obs_b", "_obs_l", "_obs_ref", "Tz_hat", "T_hat", "L_hat", "_sw_acc", "_sw_ref")

    def __init__(self, model: VehicleModel, gains: dict[str, float], prefix: str, fields: dict[str, str],
                 law: Callable[[ChannelGains], ChannelLaw], name: str) -> None:
        self.name = name
        self.law = law
        self.M, self.L0, self.kc, self.g = model.airframe.M, model.payload.L0, model.payload.k, model.airframe.g
        self.Ixx, self.Iyy, self.Izz = model.airframe.Ixx, model.airframe.Iyy, model.airframe.Izz
        self.thrust_max = model.airframe.max_thrust
        self.gains = dict(gains)
        self.gx, self.gz, self.gatt, self.gyaw, self.ga, self.gb = (
            channel_gains(gains, f"{prefix}_{ch}", fields) for ch in CHANNELS)
        #: the law of each channel, its constants derived once
        self._lx, self._lz, self._latt, self._lyaw, self._la, self._lb = (
            law(g) for g in (self.gx, self.gz, self.gatt, self.gyaw, self.ga, self.gb))
        self.eta1, self.eta2, self.v0 = gains[f"{prefix}_ETA1"], gains[f"{prefix}_ETA2"], gains[f"{prefix}_V0"]
        self.ad_floor = gains[f"{prefix}_AD_FLOOR"]
        self.sw_ff = gains[f"{prefix}_SW_FF"]
        self.tilt_max, self.cpl = gains[f"{prefix}_TILT_MAX"], gains[f"{prefix}_SW_CPL"]
        self.tq_rp, self.tq_yaw = torque_limits(model.airframe, gains[f"{prefix}_TQ_RP"], gains[f"{prefix}_TQ_YAW"])
        w0 = gains[f"{prefix}_OBS_W0"]
        self._obs_a, self._obs_b, self._obs_l = RateObserver(w0), RateObserver(w0), RateObserver(w0)
        #: rates and accelerations of the swing reference (used when NFT_SW_FF != 0)
        w_ref = gains[f"{prefix}_SW_W0"]
        self._obs_ref = (RateObserver(w_ref), RateObserver(w_ref))
        self.reset()

    def reset(self) -> None:
        """Zero the force estimate and the observers."""
        self.Tz_hat = 0.0
        self.T_hat = 0.0
        self.L_hat = self.L0
        self._obs_a.reset()
        self._obs_b.reset()
        self._obs_l.reset()
        for obs in self._obs_ref:
            obs.reset()
        self._sw_acc: tuple[float, float, float] | None = None  # reference acceleration of the cached swing reference
        self._sw_ref = (0.0, 0.0)

    def estimates(self) -> dict[str, float]:
        """Cable force (N) and length (m) estimated from the adaptive vertical force."""
        return {"cable_force": self.T_hat, "cable_length": self.L_hat}

    def _swing_reference(self, acc: tuple[float, float, float]) -> tuple[float, float]:
        """Swing reference (alpha_d, beta_d), rad: NFT_SW_FF times the steady swing of the reference
        acceleration acc (m/s^2), recomputed only when acc changes."""
        if acc != self._sw_acc:
            a_d, b_d = steady_swing(*acc, self.g)
            self._sw_acc, self._sw_ref = acc, (self.sw_ff * a_d, self.sw_ff * b_d)
        return self._sw_ref

    def update(self, meas: Measurement, ref: Reference, dt: float) -> Command:
        """One control step: thrust (N) along body z and torques (N m) about body FLU axes."""
        M = self.M
        x, y, z = meas.pos
        vx, vy, vz = meas.vel
        phi, theta, psi = meas.euler
        # Euler angle rates from the gyro rates (frames.euler_rates_from_body_rates, written out to
        # share its cosines with the altitude loop)
        wp, wq, wr = meas.rates
        cph, sph, cth = math.cos(phi), math.sin(phi), math.cos(theta)
        rq = wq * sph + wr * cph
        dphi, dtheta, dpsi = wp + rq * math.sin(theta) / cth, wq * cph - wr * sph, rq / cth
        (xd, yd, zd), (vxd, vyd, vzd), acc = ref.pos, ref.vel, ref.acc
        axd, ayd, azd = acc
        swing = meas.swing

        # altitude with the adaptive vertical cable force (MODEL.md 4)
        # (clamps written as conditionals, equal to min/max and several times faster in CPython 3.11)
        wz, sz, dsz = self._lz.evaluate(zd - z, vzd - vz)
        cc = cph * cth
        uz = (M * (azd + self.g + wz) + self.Tz_hat) / (0.5 if cc < 0.5 else cc)
        uz = 0.0 if uz < 0.0 else uz
        thrust_max, ad_floor = self.thrust_max, self.ad_floor
        uz = thrust_max if uz > thrust_max else uz
        gamma = self.eta1 if abs(vz) > self.v0 else self.eta2
        self.Tz_hat = Tz_hat = self.Tz_hat + gamma * (ad_floor if ad_floor > dsz else dsz) * sz / M * dt

        # swing angles, their observed rates, and the force / length estimates
        if swing is not None:
            a, b = swing
            da = self._obs_a.update(a, dt)
            db = self._obs_b.update(b, dt)
            ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
            cacb = ca * cb
            self.T_hat = T_hat = Tz_hat / (0.1 if cacb < 0.1 else cacb)
            self.L_hat = L_hat = self.L0 + (0.0 if T_hat < 0.0 else T_hat) / self.kc
            dL = self._obs_l.update(L_hat, dt)
            tx_hat, ty_hat = T_hat * sa * cb, T_hat * sb
        else:
            self.T_hat, tx_hat, ty_hat = Tz_hat, 0.0, 0.0

        # horizontal loop: wanted horizontal components of the thrust axis
        uzs = 1e-3 if uz < 1e-3 else uz
        lx = self._lx
        wx = lx.evaluate(xd - x, vxd - vx)[0]
        wy = lx.evaluate(yd - y, vyd - vy)[0]
        ux = (M * (axd + wx) + tx_hat) / uzs
        uy = (M * (ayd + wy) + ty_hat) / uzs

        # anti-swing loop coupled into the horizontal command
        if swing is not None:
            L = 0.1 if L_hat < 0.1 else L_hat
            a_d = b_d = da_d = db_d = dda_d = ddb_d = 0.0
            if self.sw_ff:
                a_d, b_d = self._swing_reference(acc)
                oa, ob = self._obs_ref
                da_d = oa.update(a_d, dt)
                db_d = ob.update(b_d, dt)
                dda_d, ddb_d = oa.acc, ob.acc
            wa = self._la.evaluate(a_d - a, da_d - da)[0]
            wb = self._lb.evaluate(b_d - b, db_d - db)[0]
            f_a = -2.0 * dL * da / L + 2.0 * da * db * sb / cb
            f_b = -2.0 * dL * db / L - da * da * sb * cb
            u_a = (dda_d + wa - f_a) * M * L * cb / uzs
            u_b = (ddb_d + wb - f_b) * M * L / uzs
            ux += self.cpl * u_a
            uy += self.cpl * u_b
        phi_d, theta_d = tilt_from_direction(ux, uy, psi, self.tilt_max)

        # attitude loop (paper Eq. 15 without the unknown rotor-gyro term)
        latt, Ixx, Iyy, Izz = self._latt, self.Ixx, self.Iyy, self.Izz
        w_phi = latt.evaluate(phi_d - phi, -dphi)[0]
        w_theta = latt.evaluate(theta_d - theta, -dtheta)[0]
        w_psi = self._lyaw.evaluate(wrap_pi(ref.yaw - psi), -dpsi)[0]
        tau_x = Ixx * w_phi - dtheta * dpsi * (Iyy - Izz)
        tau_y = Iyy * w_theta - dphi * dpsi * (Izz - Ixx)
        tau_z = Izz * w_psi - dphi * dtheta * (Ixx - Iyy)
        return Command(uz, clip_torque(tau_x, tau_y, tau_z, self.tq_rp, self.tq_yaw))


def make_nftsmc(model: VehicleModel, gains: dict[str, float] | None = None) -> SlidingModeController:
    """The paper's nonsingular fast terminal sliding-mode controller."""
    return SlidingModeController(model, merged(nftsmc_defaults(), gains), "NFT", NFT_FIELDS,
                                 NftChannel, "nftsmc")


def make_lsmc(model: VehicleModel, gains: dict[str, float] | None = None) -> SlidingModeController:
    """The conventional linear sliding-mode baseline, same structure, s = e_dot + lambda e."""
    return SlidingModeController(model, merged(lsmc_defaults(), gains), "LSM", LINEAR_FIELDS,
                                 LinearChannel, "lsmc")
