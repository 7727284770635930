"""Controllers of N vehicles stepped together (numpy over vehicles).

`BatchSlidingMode` is `sliding_mode.SlidingModeController` (NFTSMC or LSMC), `BatchPidLqr`
is `pid_lqr.PidLqrController` and `BatchEnergy` is `energy.EnergyController`, vectorised: built from one single-vehicle controller per
vehicle, each reads their gains and repeats their update in the same floating-point order,
so vehicle i gets the command controller i would give. `batch_controller` picks the class.
Arrays have the vehicle on the last axis; world ENU, body FLU, SI units.
"""
from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from autopilot.control.base import Controller
from autopilot.control.energy import EnergyController
from autopilot.control.lqr_attitude import LqrAttitude
from autopilot.control.pid_lqr import PidLqrController
from autopilot.control.sliding import ChannelGains, LinearChannel, NftChannel
from autopilot.control.sliding_mode import SlidingModeController, steady_swing


class ChannelArrays:
    """Gains of C channels of N vehicles, each field an array of shape (C, N), with derived constants."""

    def __init__(self, rows: Sequence[Sequence[ChannelGains]]) -> None:
        g = np.array(rows, dtype=float).transpose(2, 0, 1)  # (field, C, N)
        self.c1, self.c2, self.k, self.eps, self.mu1, self.mu2, self.delta = g
        self.c1mu1, self.c2mu2 = self.c1 * self.mu1, self.c2 * self.mu2
        self.mu1m1, self.mu2m1 = self.mu1 - 1.0, self.mu2 - 1.0


BatchLaw = Callable[[np.ndarray, np.ndarray, ChannelArrays], tuple[np.ndarray, np.ndarray, np.ndarray]]


def nft_channels(e: np.ndarray, e_dot: np.ndarray, g: ChannelArrays) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Terminal law of C channels at once, (w, s, ds/de_dot) each (C, N), as sliding.NftChannel."""
    pe = np.abs(e) ** g.mu1m1
    pd = np.abs(e_dot) ** g.mu2m1
    s = e + g.c1 * (e * pe) + g.c2 * (e_dot * pd)
    ds = g.c2mu2 * pd
    eq = np.divide(e_dot * (1.0 + g.c1mu1 * pe), ds, out=np.zeros_like(ds), where=ds != 0.0)
    w = eq + g.k * s + g.eps * np.clip(s / g.delta, -1.0, 1.0)
    return w, s, ds


def linear_channels(e: np.ndarray, e_dot: np.ndarray, g: ChannelArrays) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear law of C channels at once, (w, s, ds/de_dot) each (C, N), as sliding.LinearChannel."""
    s = e_dot + g.c1 * e
    w = g.c1 * e_dot + g.k * s + g.eps * np.clip(s / g.delta, -1.0, 1.0)
    return w, s, np.ones_like(s)


_BATCH_LAWS: dict[type, BatchLaw] = {NftChannel: nft_channels, LinearChannel: linear_channels}


class BatchObserver:
    """RateObserver of N signals at once (observer.RateObserver, same update order)."""

    def __init__(self, w0: np.ndarray, zeta: np.ndarray) -> None:
        self.w0, self.zeta = w0, zeta
        self.w0w0, self.zw2 = w0 * w0, 2.0 * zeta * w0
        self.started = False
        self.x = self.v = self.acc = np.zeros_like(w0)

    def update(self, y: np.ndarray, dt: float, mask: np.ndarray) -> np.ndarray:
        """Feed samples y (N,) taken dt seconds apart where mask holds; returns the rates (N,)."""
        if not self.started:
            self.x, self.v, self.started = np.where(mask, y, self.x), np.zeros_like(y), True
            return self.v
        r = y - self.x
        acc = self.w0w0 * r
        v = self.v + acc * dt
        x = self.x + (v + self.zw2 * r) * dt
        self.v, self.x, self.acc = np.where(mask, v, self.v), np.where(mask, x, self.x), np.where(mask, acc, self.acc)
        return self.v


class BatchSlidingMode:
    """N SlidingModeControllers (one law, any gains and vehicle parameters each) updated together."""

    def __init__(self, controllers: Sequence[SlidingModeController]) -> None:
        laws = {c.law for c in controllers}
        if len(laws) != 1 or not laws <= set(_BATCH_LAWS):
            raise ValueError("a batch needs controllers of one sliding-mode law (nftsmc or lsmc)")
        self.name = controllers[0].name
        self._law = _BATCH_LAWS[laws.pop()]

        def col(attr: str) -> np.ndarray:
            return np.array([getattr(c, attr) for c in controllers], dtype=float)

        self.M, self.L0, self.kc, self.g = col("M"), col("L0"), col("kc"), col("g")
        self.Ixx, self.Iyy, self.Izz = col("Ixx"), col("Iyy"), col("Izz")
        self.thrust_max = col("thrust_max")
        self.eta1, self.eta2, self.v0 = col("eta1"), col("eta2"), col("v0")
        self.ad_floor, self.tilt_max, self.cpl = col("ad_floor"), col("tilt_max"), col("cpl")
        self.lim = np.sin(self.tilt_max)
        self.sw_ff = col("sw_ff")
        self._g_levels, self._g_index = np.unique(self.g, return_inverse=True)
        self.tq_rp, self.tq_yaw = col("tq_rp"), col("tq_yaw")
        #: stage 1 channels z, x, y, alpha, beta; stage 2 phi, theta, psi
        self.g1 = ChannelArrays([[c.gz for c in controllers], [c.gx for c in controllers], [c.gx for c in controllers],
                                 [c.ga for c in controllers], [c.gb for c in controllers]])
        self.g2 = ChannelArrays([[c.gatt for c in controllers], [c.gatt for c in controllers],
                                 [c.gyaw for c in controllers]])
        def observer(name: str, i: int = 0) -> BatchObserver:
            obs = [getattr(c, name) for c in controllers]
            obs = [o[i] for o in obs] if name == "_obs_ref" else obs
            return BatchObserver(np.array([o.w0 for o in obs], dtype=float), np.array([o.zeta for o in obs], dtype=float))

        #: swing alpha, beta, cable length; then the swing reference's alpha_d, beta_d
        self._obs = [observer("_obs_a"), observer("_obs_b"), observer("_obs_l"), observer("_obs_ref", 0),
                     observer("_obs_ref", 1)]
        self.n = len(controllers)
        self.reset()

    def reset(self) -> None:
        """Zero the force estimates and the observers."""
        self.Tz_hat = np.zeros(self.n)
        self.T_hat = np.zeros(self.n)
        self.L_hat = self.L0.copy()
        for obs in self._obs:
            obs.started = False
            obs.x = obs.v = obs.acc = np.zeros(self.n)

    def estimates(self) -> dict[str, np.ndarray]:
        """Cable force (N) and length (m) estimates of every vehicle, shape (N,)."""
        return {"cable_force": self.T_hat, "cable_length": self.L_hat}

    def update(self, pos: np.ndarray, vel: np.ndarray, euler: np.ndarray, euler_rates: np.ndarray,
               swing: np.ndarray, has_swing: np.ndarray, ref, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One step of every controller: thrusts (N,) in N and torques (3, N) in N m.

        pos, vel, euler (3, N) world ENU / rad; euler_rates (3, N) rad/s, the Euler angle
        derivatives the single controller derives from the gyro rates; swing (2, N) rad, used
        where has_swing (N,) holds; ref a Reference shared by all vehicles.
        """
        M, g = self.M, self.g
        x, y, z = pos
        vx, vy, vz = vel
        phi, theta, psi = euler
        dphi, dtheta, dpsi = euler_rates
        (xd, yd, zd), (vxd, vyd, vzd), (axd, ayd, azd) = ref.pos, ref.vel, ref.acc
        a, b = swing

        # observers first: the stage-1 channels need the swing rates
        da = self._obs[0].update(a, dt, has_swing)
        db = self._obs[1].update(b, dt, has_swing)
        a_d, b_d = self._swing_reference(ref.acc)
        ff = has_swing & (self.sw_ff != 0.0)
        da_d = self._obs[3].update(a_d, dt, ff)
        db_d = self._obs[4].update(b_d, dt, ff)
        dda_d, ddb_d = self._obs[3].acc, self._obs[4].acc
        w1, s1, ds1 = self._law(np.array([zd - z, xd - x, yd - y, a_d - a, b_d - b]),
                                np.array([vzd - vz, vxd - vx, vyd - vy, da_d - da, db_d - db]), self.g1)
        wz, wx, wy, wa, wb = w1

        # altitude with the adaptive vertical cable force
        cc = np.maximum(np.cos(phi) * np.cos(theta), 0.5)
        uz = (M * (azd + g + wz) + self.Tz_hat) / cc
        uz = np.minimum(np.maximum(uz, 0.0), self.thrust_max)
        gamma = np.where(np.abs(vz) > self.v0, self.eta1, self.eta2)
        self.Tz_hat = self.Tz_hat + gamma * np.maximum(ds1[0], self.ad_floor) * s1[0] / M * dt

        # force and length estimates
        ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
        T_hat = self.Tz_hat / np.maximum(ca * cb, 0.1)
        L_hat = self.L0 + np.maximum(T_hat, 0.0) / self.kc
        self.T_hat = np.where(has_swing, T_hat, self.Tz_hat)
        self.L_hat = np.where(has_swing, L_hat, self.L_hat)
        dL = self._obs[2].update(self.L_hat, dt, has_swing)
        tx_hat = np.where(has_swing, self.T_hat * sa * cb, 0.0)
        ty_hat = np.where(has_swing, self.T_hat * sb, 0.0)

        # horizontal loop and the anti-swing coupling
        uzs = np.maximum(uz, 1e-3)
        ux = (M * (axd + wx) + tx_hat) / uzs
        uy = (M * (ayd + wy) + ty_hat) / uzs
        L = np.maximum(self.L_hat, 0.1)
        f_a = -2.0 * dL * da / L + 2.0 * da * db * sb / cb
        f_b = -2.0 * dL * db / L - da * da * sb * cb
        u_a = (dda_d + wa - f_a) * M * L * cb / uzs
        u_b = (ddb_d + wb - f_b) * M * L / uzs
        ux = np.where(has_swing, ux + self.cpl * u_a, ux)
        uy = np.where(has_swing, uy + self.cpl * u_b, uy)
        phi_d, theta_d = tilt_from_direction(ux, uy, psi, self.lim)

        # attitude loop
        e_yaw = (ref.yaw - psi + np.pi) % (2.0 * np.pi) - np.pi
        w2, _, _ = self._law(np.array([phi_d - phi, theta_d - theta, e_yaw]),
                             np.array([-dphi, -dtheta, -dpsi]), self.g2)
        w_phi, w_theta, w_psi = w2
        tau_x = self.Ixx * w_phi - dtheta * dpsi * (self.Iyy - self.Izz)
        tau_y = self.Iyy * w_theta - dphi * dpsi * (self.Izz - self.Ixx)
        tau_z = self.Izz * w_psi - dphi * dtheta * (self.Ixx - self.Iyy)
        return uz, clip_torque(tau_x, tau_y, tau_z, self.tq_rp, self.tq_yaw)

    def _swing_reference(self, acc: tuple) -> tuple[np.ndarray, np.ndarray]:
        """Swing references (alpha_d, beta_d), rad: 0, or NFT_SW_FF times the steady swing of the reference acceleration."""
        if not np.any(self.sw_ff):
            return np.zeros(self.n), np.zeros(self.n)
        steady = np.array([steady_swing(*acc, g) for g in self._g_levels]).T[:, self._g_index]  # (2, N)
        return (np.where(self.sw_ff != 0.0, self.sw_ff * steady[0], 0.0),
                np.where(self.sw_ff != 0.0, self.sw_ff * steady[1], 0.0))


class BatchPidLqr:
    """N PidLqrControllers (PID position loop over the LQR attitude loop) updated together."""

    def __init__(self, controllers: Sequence[PidLqrController]) -> None:
        self.name = controllers[0].name

        def col(get: Callable) -> np.ndarray:
            return np.array([get(c) for c in controllers], dtype=float)

        self.mass, self.grav, self.thrust_max = col(lambda c: c.mass), col(lambda c: c.grav), col(lambda c: c.thrust_max)
        self.kxy, self.kz = col(lambda c: c.kxy).T, col(lambda c: c.kz).T  # (P, I, D) rows
        self.i_max, self.lim = col(lambda c: c.i_max), np.sin(col(lambda c: c.tilt_max))
        self.att = BatchLqrAttitude([c.att for c in controllers])
        self.n = len(controllers)
        self.reset()

    def reset(self) -> None:
        """Zero the error integrals."""
        self.ix = self.iy = self.iz = np.zeros(self.n)

    def estimates(self) -> dict[str, np.ndarray]:
        """No estimates (NaN), as the single law."""
        return {"cable_force": np.full(self.n, np.nan), "cable_length": np.full(self.n, np.nan)}

    def update(self, pos: np.ndarray, vel: np.ndarray, euler: np.ndarray, euler_rates: np.ndarray,
               swing: np.ndarray, has_swing: np.ndarray, ref, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One step of every controller: thrusts (N,) in N and torques (3, N) in N m (swing unused)."""
        x, y, z = pos
        vx, vy, vz = vel
        ex, ey, ez = ref.pos[0] - x, ref.pos[1] - y, ref.pos[2] - z
        im = self.i_max
        self.ix = np.clip(self.ix + ex * dt, -im, im)
        self.iy = np.clip(self.iy + ey * dt, -im, im)
        self.iz = np.clip(self.iz + ez * dt, -im, im)
        p, i, d = self.kxy
        ax = p * ex + i * self.ix + d * (ref.vel[0] - vx)
        ay = p * ey + i * self.iy + d * (ref.vel[1] - vy)
        p, i, d = self.kz
        az = p * ez + i * self.iz + d * (ref.vel[2] - vz)
        phi, theta, _ = euler
        cc = np.maximum(np.cos(phi) * np.cos(theta), 0.5)
        uz = np.minimum(np.maximum(self.mass * (self.grav + az) / cc, 0.0), self.thrust_max)
        us = np.maximum(uz, 1e-3)
        phi_d, theta_d = tilt_from_direction(self.mass * ax / us, self.mass * ay / us, euler[2], self.lim)
        return uz, self.att.torque(euler, euler_rates, phi_d, theta_d, ref.yaw)


class BatchEnergy:
    """N EnergyControllers (passivity horizontal law, adaptive-mass altitude, LQR attitude) updated together."""

    def __init__(self, controllers: Sequence[EnergyController]) -> None:
        self.name = controllers[0].name

        def col(attr: str) -> np.ndarray:
            return np.array([getattr(c, attr) for c in controllers], dtype=float)

        self.M, self.L0, self.kc, self.grav = col("M"), col("L0"), col("kc"), col("grav")
        self.thrust_max, self.kp, self.kd, self.lam = col("thrust_max"), col("kp"), col("kd"), col("lam")
        self.lz, self.kz, self.gamma, self.lim = col("lz"), col("kz"), col("gamma"), np.sin(col("tilt_max"))
        self.att = BatchLqrAttitude([c.att for c in controllers])
        self._obs = [BatchObserver(np.array([getattr(c, name).w0 for c in controllers], dtype=float),
                                   np.array([getattr(c, name).zeta for c in controllers], dtype=float))
                     for name in ("_obs_a", "_obs_b")]
        self.n = len(controllers)
        self.reset()

    def reset(self) -> None:
        """Total-mass estimates back to the quadrotors' own masses; observers cleared."""
        self.m_hat = self.M.copy()
        for obs in self._obs:
            obs.started = False
            obs.x = obs.v = obs.acc = np.zeros(self.n)

    def estimates(self) -> dict[str, np.ndarray]:
        """Static cable force (N) and length (m) implied by the estimated load masses, shape (N,)."""
        force = np.maximum(self.m_hat - self.M, 0.0) * self.grav
        return {"cable_force": force, "cable_length": self.L0 + force / self.kc}

    def update(self, pos: np.ndarray, vel: np.ndarray, euler: np.ndarray, euler_rates: np.ndarray,
               swing: np.ndarray, has_swing: np.ndarray, ref, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """One step of every controller: thrusts (N,) in N and torques (3, N) in N m."""
        x, y, z = pos
        vx, vy, vz = vel
        m_hat, grav = self.m_hat, self.grav
        ez, ezd = ref.pos[2] - z, ref.vel[2] - vz
        sigma = ezd + self.lz * ez
        yz = grav + ref.acc[2] + self.lz * ezd
        phi, theta, _ = euler
        cc = np.maximum(np.cos(phi) * np.cos(theta), 0.5)
        uz = np.minimum(np.maximum((m_hat * yz + self.kz * sigma) / cc, 0.0), self.thrust_max)
        self.m_hat = np.maximum(m_hat + self.gamma * sigma * yz * dt, 0.5 * self.M)

        a, b = swing
        da = self._obs[0].update(a, dt, has_swing)
        db = self._obs[1].update(b, dt, has_swing)
        L = self.L0 + np.maximum(m_hat - self.M, 0.0) * grav / self.kc
        ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
        lam = self.lam * L
        cx = np.where(has_swing, x + lam * sa * cb, x)
        cy = np.where(has_swing, y + lam * sb, y)
        cvx = np.where(has_swing, vx + lam * (ca * cb * da - sa * sb * db), vx)
        cvy = np.where(has_swing, vy + lam * cb * db, vy)
        fx = m_hat * ref.acc[0] - self.kp * (cx - ref.pos[0]) - self.kd * (cvx - ref.vel[0])
        fy = m_hat * ref.acc[1] - self.kp * (cy - ref.pos[1]) - self.kd * (cvy - ref.vel[1])
        us = np.maximum(uz, 1e-3)
        phi_d, theta_d = tilt_from_direction(fx / us, fy / us, euler[2], self.lim)
        return uz, self.att.torque(euler, euler_rates, phi_d, theta_d, ref.yaw)


class BatchLqrAttitude:
    """N LqrAttitude loops (lqr_attitude.LqrAttitude) evaluated together."""

    def __init__(self, loops: Sequence[LqrAttitude]) -> None:
        self.inertia = np.array([a.I for a in loops], dtype=float).T  # (axis, N)
        self.k = np.array([a.k for a in loops], dtype=float).transpose(1, 2, 0)  # (axis, angle/rate, N)
        self.rp_max = np.array([a.rp_max for a in loops], dtype=float)
        self.yaw_max = np.array([a.yaw_max for a in loops], dtype=float)

    def torque(self, euler: np.ndarray, euler_rates: np.ndarray, phi_d: np.ndarray, theta_d: np.ndarray,
               psi_d: float) -> np.ndarray:
        """LQR torques (3, N), N m, for the attitude errors plus the Euler cross-coupling, clipped."""
        phi, theta, psi = euler
        dphi, dtheta, dpsi = euler_rates
        ixx, iyy, izz = self.inertia
        (k1, k2), (k3, k4), (k5, k6) = self.k
        e_yaw = (psi_d - psi + np.pi) % (2.0 * np.pi) - np.pi
        return clip_torque(k1 * (phi_d - phi) - k2 * dphi - dtheta * dpsi * (iyy - izz),
                           k3 * (theta_d - theta) - k4 * dtheta - dphi * dpsi * (izz - ixx),
                           k5 * e_yaw - k6 * dpsi - dphi * dtheta * (ixx - iyy), self.rp_max, self.yaw_max)


BatchController = BatchSlidingMode | BatchPidLqr | BatchEnergy


def batch_controller(controllers: Sequence[Controller]) -> BatchController:
    """The batched form of N controllers of one law; ValueError when the law has none or they differ."""
    kinds = {type(c) for c in controllers}
    if kinds == {PidLqrController}:
        return BatchPidLqr(controllers)
    if kinds == {EnergyController}:
        return BatchEnergy(controllers)
    if kinds == {SlidingModeController}:
        return BatchSlidingMode(controllers)
    raise ValueError(f"no batched form for {sorted(k.__name__ for k in kinds)}; batched: nftsmc, lsmc, pid-lqr, energy")


def tilt_from_direction(vx: np.ndarray, vy: np.ndarray, psi: np.ndarray, lim: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Desired (phi_d, theta_d), rad, as attitude.tilt_from_direction (psi the measured yaw), lim = sin(max_tilt) per vehicle."""
    n = np.hypot(vx, vy)
    over = n > lim
    vx = np.where(over, vx * lim / n, vx)
    vy = np.where(over, vy * lim / n, vy)
    sps, cps = np.sin(psi), np.cos(psi)
    phi_d = np.arcsin(vx * sps - vy * cps)
    theta_d = np.arcsin(np.clip((vx * cps + vy * sps) / np.cos(phi_d), -1.0, 1.0))
    return phi_d, theta_d


def clip_torque(tau_x, tau_y, tau_z, rp_max: np.ndarray, yaw_max: np.ndarray) -> np.ndarray:
    """Torques (3, N), N m, clipped to the roll/pitch and yaw limits, as attitude.clip_torque."""
    return np.array([np.minimum(np.maximum(tau_x, -rp_max), rp_max), np.minimum(np.maximum(tau_y, -rp_max), rp_max),
                     np.minimum(np.maximum(tau_z, -yaw_max), yaw_max)])
