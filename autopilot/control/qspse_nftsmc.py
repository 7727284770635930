"""Our law (`qspse-nftsmc`), not the paper's: the paper's NFTSMC structure with a disturbance
observer in place of its adaptation, and swing-aware reference shaping. Derivation and stability
argument in docs/adaptive_law.md.

- **Force observer** (momentum form): with `M v_dot = F - M g e3 + d`, F the thrust vector last
  commanded and d everything else acting on the vehicle (cable, wind, drag), the estimate
  `d_hat = K (M v - q)`, `q_dot = F - M g e3 + d_hat` obeys `d_hat_dot = K (d - d_hat)` whether
  the vehicle moves or not. It starts from a vertical cable force `QN_T0` (the hover-thrust
  guess). The cable tension is `T_hat = -d_hat . n` (n from the measured swing), the length
  `L_hat = L0 + T_hat / k`.
- **Position**: terminal sliding surfaces per axis, wanted force `M (a_r + w) + M g e3 - d_hat`:
  the observer cancels constant and slow forces (cable weight, wind), so no steady error.
- **Reference shaping** (`shaping.py`): between set points the load follows a smooth path whose
  acceleration stays below `QN_SH_ACC` and the vehicle flies `p_load + (L_hat / g) a_load`
  horizontally (the linear pendulum hangs behind by that much), so the load arrives at rest.
- **Anti-swing**: the paper's swing channels, referenced to the load's swing along its path
  (shaped: analytic rates; a trajectory: the steady swing of its acceleration, rates by observer).
- **Attitude**: the paper's attitude channel with our stiffer gains; tilt limited.
- **Quiet regime**: near equilibrium (reference at rest, small errors) a weight moves the noise-sensitive
  settings (rate floors, swing-rate observer, velocity filter, attitude gain) to quieter values, so
  sensor noise does not keep the vehicle jittering; any transient is flown with q = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

from autopilot.control.attitude import clip_torque, tilt_toward, torque_limits
from autopilot.control.base import FormulatedLaw, Reference, Sample
from autopilot.control.gains import NFT_FIELDS, channel_gains, channel_params, defaults_of, merged
from autopilot.control.observer import ObserverGains, ObserverState, observe, observe_with, observer_gains
from autopilot.control.shaping import Axis5, ShaperGains, ShaperState, shape
from autopilot.control.sliding import Channel, channel, surface, terminal_surface
from common.airframe import VehicleModel
from common.numeric import anywhere, atan2, clamp, cos, hypot, maximum, minimum, select, sin, zeros_like
from common.param_def import ParamDef, real_param

DUAL_FORM = True
NAME = "qspse-nftsmc"
#: swing error (rad, |alpha_d - alpha| + |beta_d - beta|) at which the coupling boost is complete
BOOST_AT_RAD: Final = 0.2
#: rad/s: a swing rate counts in the quiet regime's swing error divided by this (about the pendulum's frequency)
SWING_RATE_SCALE: Final = 3.3
_DEFAULTS: dict[str, dict[str, float]] = {}
CHANNELS = ("XY", "Z", "ATT", "YAW", "SWA", "SWB")
_CHANNEL_WHAT = {
    "XY": ("horizontal position", "m"),
    "Z": ("altitude", "m"),
    "ATT": ("roll/pitch", "rad"),
    "YAW": ("yaw", "rad"),
    "SWA": ("swing alpha", "rad"),
    "SWB": ("swing beta", "rad"),
}


def qspse_params() -> tuple[ParamDef, ...]:
    """Gains of our law: the six terminal channels, the observer, the shaper, the limits."""
    p1, p2 = 9.0 / 7.0, 11.0 / 7.0  # the paper's exponents
    rows = {  # c1, c2, k, eps, delta, mu1, mu2
        "XY": (1.365, 0.676, 3.702, 0.1, 0.2, p1, p2),
        # near-linear exponents: with 11/7 the term sig(e_dot)^(3/7) brakes the last centimetres to mm/s
        "Z": (0.5, 0.5, 4.0, 0.1, 0.05, 1.05, 1.1),
        "ATT": (10.0, 0.2, 400.0, 10.0, 0.05, p1, p2),
        "YAW": (5.0, 2.0, 20.0, 2.0, 0.05, p1, p2),
        # anti-swing and position gains tuned on Case 2 (45 / 45 deg release) with Cases 1 and 3 held
        "SWA": (3.477, 1.35, 3.17, 0.416, 0.05, p1, p2),
        "SWB": (3.391, 1.604, 4.055, 0.428, 0.05, p1, p2),
    }
    out: list[ParamDef] = []
    for ch, (c1, c2, k, eps, delta, mu1, mu2) in rows.items():
        what, unit = _CHANNEL_WHAT[ch]
        out.extend(
            channel_params(
                f"QN_{ch}",
                NFT_FIELDS,
                f"qspse-nftsmc {what}",
                unit,
                c1=c1,
                c2=c2,
                k=k,
                eps=eps,
                mu1=mu1,
                mu2=mu2,
                delta=delta,
            )
        )
    return (
        *out,
        real_param("QN_XY_RFLOOR", 0.0, 0.0, 1.0, "m/s", "rate below which the position channels' rate power is held"),
        real_param("QN_DOB_K", 12.0, 0.1, 500.0, "rad/s", "force-observer bandwidth (K dt < 1)"),
        real_param("QN_DOB_KF", 12.0, 0.1, 500.0, "rad/s", "low-pass on the force estimate: rejects velocity noise"),
        real_param(
            "QN_VEL_KF",
            1000.0,
            0.1,
            1000.0,
            "rad/s",
            "velocity filter crossover (>= 1/dt: the measurement as it comes)",
        ),
        real_param("QN_EST_KF", 4.0, 0.1, 500.0, "rad/s", "low-pass on the tension and length estimates"),
        real_param("QN_SWZ_C", 0.368, 0.0, 2.0, "s", "vertical swing damping: climb rate per m/s^2 of tension change"),
        real_param("QN_SWZ_LP", 1.0, 0.01, 50.0, "rad/s", "vertical swing damping: mean-tension low-pass"),
        real_param("QN_SWZ_LEAK", 1.777, 0.0, 50.0, "1/s", "vertical swing damping: return rate of the offset"),
        real_param("QN_SWZ_MAX", 0.195, 0.0, 2.0, "m", "vertical swing damping: largest altitude offset"),
        real_param("QN_T0", 4.905, 0.0, 100.0, "N", "initial vertical cable force of the observer (hover guess)"),
        real_param("QN_SH_ACC", 0.85, 0.05, 10.0, "m/s^2", "horizontal acceleration limit of the shaped path"),
        real_param("QN_SH_ACCZ", 1.5, 0.05, 10.0, "m/s^2", "vertical acceleration limit of the shaped path"),
        real_param("QN_SH_JOIN", 2.0, 0.05, 10.0, "m/s^2", "acceleration limit of a join onto a moving reference"),
        real_param("QN_SH_TMIN", 0.5, 0.01, 60.0, "s", "shortest shaped segment"),
        real_param("QN_TILT_MAX", 0.35, 0.01, 1.5, "rad", "limit on the commanded tilt, < pi/2"),
        real_param("QN_TQ_RP", 0.4, 0.01, 1.0, "", "roll/pitch torque limit, fraction of the rotors' authority"),
        real_param("QN_TQ_YAW", 0.3, 0.01, 1.0, "", "yaw torque limit, fraction of the rotors' authority"),
        real_param("QN_OBS_W0", 40.0, 0.1, 500.0, "rad/s", "swing-rate observer bandwidth (w0 dt < 1)"),
        real_param("QN_SW_MODEL", 0.0, 0.0, 1.0, "", "weight of the pendulum model driving the swing-rate observer"),
        real_param("QN_SW_XF", 0.0, 0.0, 1.0, "", "weight of the observer's filtered swing angles in the law"),
        real_param("QN_SW_RFLOOR", 0.0, 0.0, 1.0, "rad/s", "rate below which the swing channels' rate power is held"),
        *quiet_params(),
        real_param("QN_SW_W0", 10.0, 0.1, 500.0, "rad/s", "bandwidth of the swing reference's rate observer"),
        real_param("QN_SW_CPL", 0.364, -2.0, 2.0, "", "anti-swing coupling v = u_xy + CPL u_swing (+1 damps)"),
        real_param("QN_SW_BOOST", 0.389, 0.0, 2.0, "", "coupling added at a swing error of 0.2 rad or more"),
    )


def quiet_params() -> tuple[ParamDef, ...]:
    """The quiet regime (docs/adaptive_law.md, section 6): near equilibrium the noise-sensitive settings
    move to these values, weighted by how quiet the flight is."""
    return (
        real_param(
            "QN_QT_RISE", 4.0, 0.0, 100.0, "1/s", "quiet regime: rate at which its weight rises (0: never quiet)"
        ),
        real_param("QN_QT_POS", 0.2, 1e-3, 10.0, "m", "quiet regime: position error at which it ends"),
        real_param(
            "QN_QT_SW", 0.1, 1e-3, 3.0, "rad", "quiet regime: swing error (angles + rates / 3.3 rad/s) at which it ends"
        ),
        real_param("QN_QT_VEL", 0.05, 1e-3, 10.0, "m/s", "quiet regime: reference speed at which it ends"),
        real_param("QN_QT_ACC", 0.05, 1e-3, 10.0, "m/s^2", "quiet regime: reference acceleration at which it ends"),
        real_param("QN_QT_OBS_W0", 8.0, 0.1, 500.0, "rad/s", "quiet regime: swing-rate observer bandwidth"),
        real_param("QN_QT_XY_RFL", 0.03, 0.0, 1.0, "m/s", "quiet regime: position channels' rate floor"),
        real_param("QN_QT_SW_RFL", 0.05, 0.0, 1.0, "rad/s", "quiet regime: swing channels' rate floor"),
        real_param("QN_QT_VEL_KF", 5.0, 0.1, 1000.0, "rad/s", "quiet regime: velocity filter crossover"),
        real_param("QN_QT_SW_XF", 1.0, 0.0, 1.0, "", "quiet regime: weight of the observer's filtered swing angles"),
        real_param("QN_QT_ATT_K", 150.0, 0.0, 1000.0, "1/s", "quiet regime: attitude channels' reaching gain k"),
    )


def qspse_defaults() -> dict[str, float]:
    """Our law's gains by parameter name."""
    table = _DEFAULTS.get(NAME)
    if table is None:
        table = _DEFAULTS[NAME] = defaults_of(qspse_params())
    return dict(table)


@dataclass(frozen=True, slots=True)
class QspseConstants:
    """Constants of our law (SI units), derived once from the vehicle model and the gains."""

    M: float  #: quadrotor mass, kg
    L0: float  #: unstretched cable length, m
    kc: float  #: cable stiffness, N/m
    g: float  #: m/s^2
    ixx: float
    iyy: float
    izz: float
    thrust_max: float  #: N
    ch_x: Channel
    ch_z: Channel
    ch_att: Channel
    ch_yaw: Channel
    ch_a: Channel
    ch_b: Channel
    dob_k: float  #: 1/s
    dob_kf: float  #: 1/s
    est_kf: float  #: 1/s
    swz_c: float  #: s
    swz_lp: float  #: 1/s
    swz_leak: float  #: 1/s
    swz_max: float  #: m
    t0: float  #: N
    shaper: ShaperGains
    sin_tilt_max: float
    cpl: float
    boost: float
    tq_rp: float  #: N m
    tq_yaw: float  #: N m
    obs: ObserverGains
    obs_ref: ObserverGains
    sw_model: float
    swf: float
    vel_kf: float  #: 1/s
    xy_rfloor: float  #: m/s
    sw_rfloor: float  #: rad/s
    obs_w0: float  #: rad/s
    att_k: float  #: 1/s
    qt_rise: float  #: 1/s
    qt_pos: float  #: m
    qt_sw: float  #: rad
    qt_vel: float  #: m/s
    qt_acc: float  #: m/s^2
    qt_obs_w0: float  #: rad/s
    qt_xy_rfl: float  #: m/s
    qt_sw_rfl: float  #: rad/s
    qt_vel_kf: float  #: 1/s
    qt_sw_xf: float
    qt_att_k: float  #: 1/s


def qspse_constants(model: VehicleModel, gains: dict[str, float]) -> QspseConstants:
    """Constants of our law for a vehicle model and a full gain table."""
    chans = [channel(channel_gains(gains, f"QN_{ch}", NFT_FIELDS), True) for ch in CHANNELS]
    a = model.airframe
    tq_rp, tq_yaw = torque_limits(a, gains["QN_TQ_RP"], gains["QN_TQ_YAW"])
    return QspseConstants(
        a.M,
        model.payload.L0,
        model.payload.k,
        a.g,
        a.Ixx,
        a.Iyy,
        a.Izz,
        a.max_thrust,
        chans[0],
        chans[1],
        chans[2],
        chans[3],
        chans[4],
        chans[5],
        gains["QN_DOB_K"],
        gains["QN_DOB_KF"],
        gains["QN_EST_KF"],
        gains["QN_SWZ_C"],
        gains["QN_SWZ_LP"],
        gains["QN_SWZ_LEAK"],
        gains["QN_SWZ_MAX"],
        gains["QN_T0"],
        ShaperGains(gains["QN_SH_ACC"], gains["QN_SH_ACCZ"], gains["QN_SH_TMIN"], gains["QN_SH_JOIN"]),
        math.sin(gains["QN_TILT_MAX"]),
        gains["QN_SW_CPL"],
        gains["QN_SW_BOOST"],
        tq_rp,
        tq_yaw,
        observer_gains(gains["QN_OBS_W0"]),
        observer_gains(gains["QN_SW_W0"]),
        gains["QN_SW_MODEL"],
        gains["QN_SW_XF"],
        gains["QN_VEL_KF"],
        gains["QN_XY_RFLOOR"],
        gains["QN_SW_RFLOOR"],
        gains["QN_OBS_W0"],
        gains["QN_ATT_K"],
        gains["QN_QT_RISE"],
        gains["QN_QT_POS"],
        gains["QN_QT_SW"],
        gains["QN_QT_VEL"],
        gains["QN_QT_ACC"],
        gains["QN_QT_OBS_W0"],
        gains["QN_QT_XY_RFL"],
        gains["QN_QT_SW_RFL"],
        gains["QN_QT_VEL_KF"],
        gains["QN_QT_SW_XF"],
        gains["QN_QT_ATT_K"],
    )


#: alpha_d, beta_d, alpha_s, beta_s (rad), the offset's parts of alpha_d's rate and acceleration, of beta_d's
#: (rad/s, rad/s^2): `_swing_reference`
SwingReference = tuple[float, float, float, float, float, float, float, float]


class QspseState:
    """Observer momentum q (N s), force estimate d (N) and its low-pass e (N), world ENU; the last
    commanded thrust vector f (N); tension T_hat (N) and length L_hat (m); the shaper; the rate observers;
    the swing reference of the shaped path (`_swing_reference`), the reference's acceleration as the shaper
    carries it (m/s^2) and its steady swing (rad)."""

    __slots__ = (
        "qx",
        "qy",
        "qz",
        "dx",
        "dy",
        "dz",
        "ex",
        "ey",
        "ez",
        "fx",
        "fy",
        "fz",
        "rx",
        "ry",
        "rz",
        "started",
        "T_hat",
        "L_hat",
        "p_bar",
        "z_off",
        "shaper",
        "obs_a",
        "obs_b",
        "obs_l",
        "obs_ra",
        "obs_rb",
        "quiet",
        "swing_ref",
        "carried",
        "carried_swing",
    )

    def __init__(self, c: QspseConstants) -> None:
        z = zeros_like(c.M)
        self.qx, self.qy, self.qz = z, z, z
        self.dx, self.dy, self.dz = z, z, z - c.t0
        self.ex, self.ey, self.ez = z, z, z - c.t0
        self.fx, self.fy, self.fz = z, z, z + (c.M * c.g + c.t0)
        self.rx, self.ry, self.rz = z, z, z
        self.started = z
        self.T_hat = z + c.t0
        self.L_hat = z + c.L0 + c.t0 / c.kc
        self.p_bar = z
        self.z_off = z
        self.shaper = ShaperState(c.M)
        self.obs_a = ObserverState(c.M)
        self.obs_b = ObserverState(c.M)
        self.obs_l = ObserverState(c.M)
        self.obs_ra = ObserverState(c.M)
        self.obs_rb = ObserverState(c.M)
        self.quiet = z
        self.swing_ref: SwingReference = (z, z, z, z, z, z, z, z)  # (set on the first step: the shaper computes it)
        nan = z + math.nan  # (none yet: computed on the first step)
        self.carried = (nan, nan, nan)
        self.carried_swing = (z, z)


def new_state(c: QspseConstants) -> QspseState:
    """A cleared state: force estimate at the initial vertical cable force."""
    return QspseState(c)


def estimates(c: QspseConstants, s: QspseState) -> tuple[float, float]:
    """Cable tension (N) and length (m) from the force observer."""
    return s.T_hat, s.L_hat


def _swing_of(ax: float, ay: float, az: float, g: float) -> tuple[float, float, float, float]:
    """Steady swing (alpha, beta) rad of a load under acceleration (ax, ay, az) m/s^2, with
    N = |(ax, g + az)| and the denominator of beta's derivative."""
    nz = az + g
    n = hypot(ax, nz)
    return atan2(ax, nz), atan2(ay, n), n, n * n + ay * ay


def _swing_reference(
    st: QspseState, sx: Axis5, sy: Axis5, sz: Axis5, hx: Axis5, hy: Axis5, hz: Axis5, grav: float
) -> SwingReference:
    """The load's swing along the shaped path (s*: the path, h*: its offset, per axis p, v, a, j, snap):
    alpha_d, beta_d (rad) of its acceleration; alpha_s, beta_s of the reference's acceleration as the shaper
    carries it (a held setpoint's step blended); the offset's analytic parts of the rates and accelerations
    of alpha_d and beta_d (rad/s, rad/s^2: its jerk and snap; the denominators' own rates left out)."""
    lax, lay, laz = sx[2], sy[2], sz[2]
    a_d, b_d, nn, den_b = _swing_of(lax, lay, laz, grav)
    nz = laz + grav
    den_a = nn * nn
    dn = (nz * hz[3] + lax * hx[3]) / nn
    ddn = (nz * hz[4] + lax * hx[4]) / nn
    # (the reference's acceleration as the shaper carries it: constant while a setpoint is held, so its swing
    # is computed only where it changed)
    cx, cy, cz = sx[2] - hx[2], sy[2] - hy[2], sz[2] - hz[2]
    last = st.carried
    if anywhere((cx != last[0]) | (cy != last[1]) | (cz != last[2])):
        a_c, b_c, _, _ = _swing_of(cx, cy, cz, grav)
        st.carried, st.carried_swing = (cx, cy, cz), (a_c, b_c)
    a_s, b_s = st.carried_swing
    return (
        a_d,
        b_d,
        a_s,
        b_s,
        (hx[3] * nz - lax * hz[3]) / den_a,
        (hx[4] * nz - lax * hz[4]) / den_a,
        (hy[3] * nn - lay * dn) / den_b,
        (hy[4] * nn - lay * ddn) / den_b,
    )


def step(
    c: QspseConstants,
    st: QspseState,
    s: Sample,
    has_swing: bool,
    ref: Reference,
    dt: float,
) -> tuple[float, float, float, float]:
    """One control step: thrust (N) along body z and torques (N m) about body FLU axes."""
    x, y, z, vx, vy, vz, phi, theta, psi, dphi, dtheta, dpsi, a, b = s
    M, grav = c.M, c.g
    # the quiet regime's weight (last step's): 0 in a transient, 1 near equilibrium; each noise-sensitive
    # setting moves from its value toward its quiet value by that weight (section 6)
    q = st.quiet

    # force observer: d_hat = K (M v - q), q_dot = f - M g e3 + d_hat (f: the last thrust vector)
    first = st.started < 0.5
    k = c.dob_k
    qx = select(first, M * vx - st.dx / k, st.qx + (st.fx + st.dx) * dt)
    qy = select(first, M * vy - st.dy / k, st.qy + (st.fy + st.dy) * dt)
    qz = select(first, M * vz - st.dz / k, st.qz + (st.fz - M * grav + st.dz) * dt)
    st.qx, st.qy, st.qz = qx, qy, qz
    dx, dy, dz = k * (M * vx - qx), k * (M * vy - qy), k * (M * vz - qz)
    st.dx, st.dy, st.dz = dx, dy, dz
    st.started = zeros_like(qx) + 1.0
    # low-pass of the estimate: d_hat carries K M times the velocity noise unfiltered
    kf = c.dob_kf * dt
    dx = st.ex + kf * (dx - st.ex)
    dy = st.ey + kf * (dy - st.ey)
    dz = st.ez + kf * (dz - st.ez)
    st.ex, st.ey, st.ez = dx, dy, dz
    # velocity for the position channels: complementary filter, the acceleration of the last thrust
    # vector and the filtered force estimate integrated, pulled to the measurement at QN_VEL_KF
    kv = clamp(c.vel_kf * dt, 0.0, 1.0)
    # (the quiet regime's crossover on the horizontal axes only: on a plant with rotor lag the thrust
    # model is off vertically, and a slow vertical crossover let the altitude wander 2.6 cm)
    kvh = kv + q * (clamp(c.qt_vel_kf * dt, 0.0, 1.0) - kv)
    vfx = st.rx + ((st.fx + dx) / M) * dt
    vfy = st.ry + ((st.fy + dy) / M) * dt
    vfz = st.rz + ((st.fz + dz) / M - grav) * dt
    vx = select(first, vx, vx + (1.0 - kvh) * (vfx - vx))
    vy = select(first, vy, vy + (1.0 - kvh) * (vfy - vy))
    vz = select(first, vz, vz + (1.0 - kv) * (vfz - vz))
    st.rx, st.ry, st.rz = vx, vy, vz

    # tension along the measured cable direction n (load to vehicle), length from the stiffness
    ca, sa, cb, sb = cos(a), sin(a), cos(b), sin(b)
    T_raw = maximum(select(has_swing, -(dx * sa * cb + dy * sb + dz * ca * cb), -dz), 0.0)
    # the reported estimates are low-passed once more (QN_EST_KF); the law uses the length as it comes
    # (a slower one shifts the shaped path while a wrong initial guess is being unlearnt)
    T_hat = st.T_hat + c.est_kf * dt * (T_raw - st.T_hat)
    st.T_hat = T_hat
    st.L_hat = c.L0 + T_hat / c.kc
    L_now = c.L0 + T_raw / c.kc
    L = maximum(L_now, 0.1)

    # reference: the shaped path joins the reference smoothly after every jump (a new set point);
    # the load follows the shaped path and the vehicle flies ahead of it by the offset's pendulum
    # lag: vehicle = path + L h_ddot / (g + a_z) horizontally (flat output of the linear pendulum)
    (sx, sy, sz), (hx, hy, hz) = shape(c.shaper, st.shaper, ref.pos, ref.vel, ref.acc, (x, y, z), dt)
    gz = grav + sz[2]
    lz = L / gz
    jz_g, sz_g = sz[3] / gz, sz[4] / gz
    xr = sx[0] + lz * hx[2]
    yr = sy[0] + lz * hy[2]
    vxr = sx[1] + lz * (hx[3] - hx[2] * jz_g)
    vyr = sy[1] + lz * (hy[3] - hy[2] * jz_g)
    axr = sx[2] + lz * (hx[4] - 2.0 * hx[3] * jz_g - hx[2] * (sz_g - 2.0 * jz_g * jz_g))
    ayr = sy[2] + lz * (hy[4] - 2.0 * hy[3] * jz_g - hy[2] * (sz_g - 2.0 * jz_g * jz_g))
    zr, vzr, azr = sz[0], sz[1], sz[2]

    # vertical swing damping: the cable does work -T n.v on the vehicle; lowering the vehicle while
    # the tension is above its mean (and raising it below) takes energy out of the swing. P is the
    # load's tension per unit mass on a fixed pivot less g: L |rate|^2 + g (cos a cos b - 1)
    # swing-rate observers driven by the pendulum's own model (a fraction QN_SW_MODEL of it): the
    # load's swing acceleration from the vehicle's, (f + d_hat) / M - g e3 (the observer's thrust and
    # raw force estimate), and the last rate estimates; the correction then only carries its error
    gxv, gyv, gzv = (st.fx + st.dx) / M, (st.fy + st.dy) / M, (st.fz + st.dz) / M
    pa, pb, pl = st.obs_a.v, st.obs_b.v, st.obs_l.v
    cbs = maximum(cb, 0.1)
    drive_a = -2.0 * pl * pa / L + 2.0 * pa * pb * sb / cbs + (gxv * ca - gzv * sa) / (L * cbs)
    drive_b = -2.0 * pl * pb / L - pa * pa * sb * cb + (gyv * cb - (gxv * sa + gzv * ca) * sb) / L
    w0 = c.obs_w0 + q * (c.qt_obs_w0 - c.obs_w0)
    w0w0, zw2 = w0 * w0, 2.0 * w0
    da = observe_with(w0w0, zw2, st.obs_a, a, dt, has_swing, c.sw_model * drive_a)
    db = observe_with(w0w0, zw2, st.obs_b, b, dt, has_swing, c.sw_model * drive_b)
    dL = observe(c.obs, st.obs_l, L_now, dt, has_swing)
    # from here the law uses the observer's filtered angles (a fraction QN_SW_XF of them)
    swf = c.swf + q * (c.qt_sw_xf - c.swf)
    a = a + swf * (st.obs_a.x - a)
    b = b + swf * (st.obs_b.x - b)
    ca, sa, cb, sb = cos(a), sin(a), cos(b), sin(b)
    P = L * (da * da * cb * cb + db * db) + grav * (ca * cb - 1.0)
    p_bar = st.p_bar + c.swz_lp * dt * (P - st.p_bar)
    st.p_bar = p_bar
    z_off = clamp(
        st.z_off + (select(has_swing, -c.swz_c * (P - p_bar), 0.0) - c.swz_leak * st.z_off) * dt,
        -c.swz_max,
        c.swz_max,
    )
    vz_off = (z_off - st.z_off) / dt
    st.z_off = z_off
    zr = zr + z_off
    vzr = vzr + vz_off

    # wanted force: M (a_r + w) + M g e3 - d_hat; thrust along it
    xy_floor = c.xy_rfloor + q * (c.qt_xy_rfl - c.xy_rfloor)
    wx = terminal_surface(c.ch_x, xr - x, vxr - vx, xy_floor)[0]
    wy = terminal_surface(c.ch_x, yr - y, vyr - vy, xy_floor)[0]
    wz = surface(c.ch_z, zr - z, vzr - vz)[0]
    Fx = M * (axr + wx) - dx
    Fy = M * (ayr + wy) - dy
    Fz = M * (azr + grav + wz) - dz
    cph, sph, cth, sth, cps, sps = cos(phi), sin(phi), cos(theta), sin(theta), cos(psi), sin(psi)
    cc = maximum(cph * cth, 0.5)
    uz = clamp(Fz / cc, 0.0, c.thrust_max)
    uzs = maximum(uz, 1e-3)
    ux = Fx / uzs
    uy = Fy / uzs

    # anti-swing about the load's swing along the path (a function of the shaped path only: when the shaper
    # gave its last result again, so is this)
    if anywhere(st.shaper.reused < 0.5):
        st.swing_ref = _swing_reference(st, sx, sy, sz, hx, hy, hz, grav)
    a_d, b_d, a_s, b_s, ka, kaa, kb, kbb = st.swing_ref
    da_obs = observe(c.obs_ref, st.obs_ra, a_s, dt, has_swing)
    db_obs = observe(c.obs_ref, st.obs_rb, b_s, dt, has_swing)
    da_d = da_obs + ka
    dda_d = st.obs_ra.acc + kaa
    db_d = db_obs + kb
    ddb_d = st.obs_rb.acc + kbb
    sw_floor = c.sw_rfloor + q * (c.qt_sw_rfl - c.sw_rfloor)
    wa = terminal_surface(c.ch_a, a_d - a, da_d - da, sw_floor)[0]
    wb = terminal_surface(c.ch_b, b_d - b, db_d - db, sw_floor)[0]
    f_a = -2.0 * dL * da / L + 2.0 * da * db * sb / cb
    f_b = -2.0 * dL * db / L - da * da * sb * cb
    u_a = (dda_d + wa - f_a) * M * L * cb / uzs
    u_b = (ddb_d + wb - f_b) * M * L / uzs
    # the coupling grows with the swing error: a large swing (a released load) is damped harder
    cpl = c.cpl + c.boost * clamp((abs(a_d - a) + abs(b_d - b)) / BOOST_AT_RAD, 0.0, 1.0)
    ux = select(has_swing, ux + cpl * u_a, ux)
    uy = select(has_swing, uy + cpl * u_b, uy)
    phi_d, theta_d = tilt_toward(ux, uy, sps, cps, c.sin_tilt_max)

    # the thrust vector this command gives (what the observer integrates next step)
    st.fx = uz * (cph * sth * cps + sph * sps)
    st.fy = uz * (cph * sth * sps - sph * cps)
    st.fz = uz * cph * cth

    # attitude loop (paper Eq. 15 without the rotor-gyro term)
    ixx, iyy, izz = c.ixx, c.iyy, c.izz
    w_phi, s_phi, _ = surface(c.ch_att, phi_d - phi, -dphi)
    w_theta, s_theta, _ = surface(c.ch_att, theta_d - theta, -dtheta)
    dk_att = q * (c.qt_att_k - c.att_k)  # the quiet regime's reaching gain: w = ... + k s
    w_phi = w_phi + dk_att * s_phi
    w_theta = w_theta + dk_att * s_theta
    w_psi = surface(c.ch_yaw, (ref.yaw - psi + math.pi) % (2.0 * math.pi) - math.pi, -dpsi)[0]
    tau_x, tau_y, tau_z = clip_torque(
        ixx * w_phi - dtheta * dpsi * (iyy - izz),
        iyy * w_theta - dphi * dpsi * (izz - ixx),
        izz * w_psi - dphi * dtheta * (ixx - iyy),
        c.tq_rp,
        c.tq_yaw,
    )

    # the quiet regime's weight for the next step: 1 while the reference is at rest (speed below half of
    # QN_QT_VEL, acceleration below half of QN_QT_ACC), the position error below half of QN_QT_POS and
    # the swing error below half of QN_QT_SW; 0 beyond any of them, linear between. It rises at
    # QN_QT_RISE per second at most and falls at once.
    m_ref = maximum((abs(vxr) + abs(vyr) + abs(vzr)) / c.qt_vel, (abs(axr) + abs(ayr) + abs(azr)) / c.qt_acc)
    m_pos = (abs(xr - x) + abs(yr - y) + abs(zr - z)) / c.qt_pos
    m_sw = select(
        has_swing,
        (abs(a_d - st.obs_a.x) + abs(b_d - st.obs_b.x) + (abs(da_d - da) + abs(db_d - db)) / SWING_RATE_SCALE)
        / c.qt_sw,
        0.0,
    )
    q_to = clamp(2.0 - 2.0 * maximum(maximum(m_ref, m_pos), m_sw), 0.0, 1.0)
    st.quiet = minimum(q + c.qt_rise * dt, q_to)
    return uz, tau_x, tau_y, tau_z


class QspseController(FormulatedLaw):
    """Our law: NFTSMC channels, force observer, swing-aware reference shaping (docs/adaptive_law.md)."""

    name = NAME
    kernel = "autopilot.control.qspse_nftsmc"

    def __init__(self, model: VehicleModel, gains: dict[str, float] | None = None) -> None:
        self.gains = merged(qspse_defaults(), gains)
        self.constants = qspse_constants(model, self.gains)
        self.state = QspseState(self.constants)

    def reset(self) -> None:
        """Observer back to its initial force, shaper and rate observers cleared."""
        self.state = QspseState(self.constants)

    def estimates(self) -> dict[str, float]:
        """Cable tension (N) and length (m) from the force observer."""
        force, length = estimates(self.constants, self.state)
        return {"cable_force": force, "cable_length": length}

    def step(self, s: Sample, has_swing: bool, ref: Reference, dt: float) -> tuple[float, float, float, float]:
        """The kernel's step on this controller's constants and state."""
        return step(self.constants, self.state, s, has_swing, ref, dt)


def make_qspse(model: VehicleModel, gains: dict[str, float] | None = None) -> QspseController:
    """Our law (qspse-nftsmc)."""
    return QspseController(model, gains)
