"""OFFBOARD: follow SET_POSITION_TARGET_LOCAL_NED setpoints, extrapolated between them, or SET_ATTITUDE_TARGET
attitude / body-rate setpoints (world ENU).

A position setpoint is read per axis: a position axis is extrapolated with that axis's velocity and
acceleration, a velocity axis integrates the position, an acceleration-only axis integrates the velocity,
an axis with nothing holds. An attitude setpoint flies through the position law as an acceleration: the
thrust direction of the attitude (or of the attitude integrated from the body rates) times the specific
thrust, less gravity, with the position and velocity references following the measured state, so nothing
pulls the vehicle back (as PX4's attitude offboard: no position or altitude hold). The horizontal part is
capped at 1 g (a 45 degree tilt)."""

from __future__ import annotations

import math

from autopilot.control.base import Reference, Vec3
from autopilot.navigator.context import NavContext, NavigatorMode
from autopilot.offboard import GRAVITY, AttitudeSetpoint
from autopilot.status import Setpoint
from autopilot.trajectory import wrap_pi
from common import frames
from common.param_def import ParamDef, real_param

ZERO: Vec3 = (0.0, 0.0, 0.0)
MAX_TILT_ACC = GRAVITY  #: m/s^2, horizontal acceleration cap of an attitude setpoint (45 degrees)

PARAMS: tuple[ParamDef, ...] = (real_param("COM_OF_LOSS_T", 1.0, 0.1, 60.0, "s", "Offboard setpoint loss timeout"),)


def _finite(x: float) -> bool:
    """math.isfinite, from the two tests mypyc compiles natively (it calls math.isfinite through the module)."""
    return not (math.isinf(x) or math.isnan(x))


_NAN3: Vec3 = (math.nan, math.nan, math.nan)


def _axis(
    p: float, v: float, a: float, base: float, vel: float, age: float, dt: float
) -> tuple[float, float, float, bool]:
    """One axis of a position setpoint: (position m, velocity m/s, acceleration m/s^2, still). p, v, a: the
    setpoint's (not finite: not given), base: the last position reference (m), vel: the last velocity reference
    (m/s), age: s since the setpoint came, dt: s since the last frame. A position extrapolates with the velocity
    and acceleration given, a velocity alone integrates the position, an acceleration alone the velocity; with
    nothing, the axis holds. still: the next frames give the same, whatever age and dt (nothing moves the axis)."""
    vi = v if _finite(v) else 0.0
    ai = a if _finite(a) else 0.0
    if _finite(p):
        return p + vi * age + 0.5 * ai * age * age, vi + ai * age, ai, not (_finite(v) or _finite(a))
    if _finite(v):
        return base + vi * dt, vi, ai, False
    if _finite(a):
        vel_i = vel + ai * dt
        return base + vel_i * dt, vel_i, ai, False
    return base, 0.0, ai, True


class SetpointInput:
    """The last offboard setpoint and when it came, on both clocks (s); fresh while either is within timeout."""

    def __init__(self) -> None:
        self.sp: Setpoint | AttitudeSetpoint | None = None
        self.t = -math.inf  #: simulated s
        self.wall = -math.inf  #: wall s

    def take(self, sp: Setpoint | AttitudeSetpoint, now: float, wall: float) -> None:
        """A valid setpoint arrived at now (simulated s) and wall (s)."""
        self.sp, self.t, self.wall = sp, now, wall

    def fresh(self, now: float, wall: float, timeout: float) -> bool:
        """A setpoint came within timeout (s) on either clock: lost only when silent on both."""
        return self.sp is not None and (now - self.t <= timeout or wall - self.wall <= timeout)


class Offboard(NavigatorMode):
    """The setpoint, extrapolated with its velocity and acceleration since it arrived (age capped at
    COM_OF_LOSS_T); velocity-only setpoints integrate the position; yaw slews at the yaw-rate limit."""

    def __init__(self, setpoints: SetpointInput) -> None:
        super().__init__()
        self.setpoints = setpoints
        self.pos: Vec3 | None = None  #: m, the position reference when integrating velocity
        self.vel: Vec3 = ZERO  #: m/s, the velocity reference when integrating acceleration
        self.yaw: float | None = None  #: rad
        self.euler: Vec3 | None = None  #: rad, the attitude integrated from body-rate setpoints
        self._acc: Vec3 = ZERO  #: m/s^2, the acceleration reference of the last position setpoint
        self._still: Setpoint | None = None  #: the setpoint whose translation references are final (see `_translate`)
        self._ref: Reference | None = None  #: the last reference given

    def reference(self, ctx: NavContext, now: float, dt: float) -> Reference:
        """The reference at now (simulated s), dt s after the last frame."""
        sp, s = self.setpoints.sp, ctx.s
        assert sp is not None  # OFFBOARD is entered and kept only with fresh setpoints
        ctx.live = False
        if isinstance(sp, AttitudeSetpoint):
            self._still = None
            return self._attitude(ctx, sp, dt)
        self.euler = None
        if sp is not self._still:  # else the translation is the last frame's (a setpoint of positions only)
            self._translate(sp, s.pos, now, dt, ctx.config.offboard_timeout)
        yaw0 = self.yaw if self.yaw is not None else s.euler[2]
        if sp.yaw is not None:  # slewed at the yaw-rate limit: a yaw step would saturate the motors
            step = ctx.gen.limits.yaw_rate * dt
            yaw = wrap_pi(yaw0 + max(-step, min(step, wrap_pi(sp.yaw - yaw0))))
        else:
            yaw = wrap_pi(yaw0 + (sp.yaw_rate or 0.0) * dt)
        self.yaw = yaw
        last = self._ref
        if (
            last is not None
            and self._still is sp
            and last.yaw == yaw
            and math.copysign(1.0, last.yaw) == math.copysign(1.0, yaw)
        ):
            return last  # the same reference as the last frame's (never changed by its users)
        pos = self.pos
        assert pos is not None  # set by `_translate`
        ref = Reference(pos, self.vel, self._acc, yaw)  # positional: no keyword dict
        self._ref = ref
        return ref

    def _translate(self, sp: Setpoint, pos_now: Vec3, now: float, dt: float, timeout: float) -> None:
        """The position, velocity and acceleration references of a position setpoint, per axis (see the class);
        `_still` becomes sp when the next frames give the same ones whatever their time (no axis extrapolates
        or integrates)."""
        age = min(max(0.0, now - self.setpoints.t), timeout)
        base = self.pos if self.pos is not None else pos_now
        given_pos = sp.pos if sp.pos is not None else _NAN3
        given_vel = sp.vel if sp.vel is not None else _NAN3
        given_acc = sp.acc if sp.acc is not None else _NAN3
        x, vx, ax, still_x = _axis(given_pos[0], given_vel[0], given_acc[0], base[0], self.vel[0], age, dt)
        y, vy, ay, still_y = _axis(given_pos[1], given_vel[1], given_acc[1], base[1], self.vel[1], age, dt)
        z, vz, az, still_z = _axis(given_pos[2], given_vel[2], given_acc[2], base[2], self.vel[2], age, dt)
        self.pos = (x, y, z)
        self.vel = (vx, vy, vz)
        self._acc = (ax, ay, az)
        self._still = sp if still_x and still_y and still_z else None
        self._ref = None

    def _attitude(self, ctx: NavContext, sp: AttitudeSetpoint, dt: float) -> Reference:
        """An attitude or body-rate setpoint as an acceleration through the position law."""
        s = ctx.s
        if sp.euler is not None:
            euler = sp.euler
        else:
            rates = sp.rates
            assert rates is not None  # an attitude setpoint has one or the other
            e = self.euler if self.euler is not None else s.euler
            d = frames.euler_rates_from_body_rates(e, rates)
            euler = (e[0] + d[0] * dt, e[1] + d[1] * dt, wrap_pi(e[2] + d[2] * dt))
        self.euler = euler
        t = frames.thrust_direction(euler[0], euler[1], euler[2])
        f = sp.specific_thrust
        ax, ay, az = t[0] * f, t[1] * f, t[2] * f - GRAVITY
        h = math.hypot(ax, ay)
        if h > MAX_TILT_ACC:
            ax, ay = ax * MAX_TILT_ACC / h, ay * MAX_TILT_ACC / h
        yaw0 = self.yaw if self.yaw is not None else s.euler[2]
        step = ctx.gen.limits.yaw_rate * dt
        yaw = wrap_pi(yaw0 + max(-step, min(step, wrap_pi(euler[2] - yaw0))))
        self.yaw = yaw
        self.pos, self.vel = s.pos, s.vel
        self._ref = None
        return Reference(s.pos, s.vel, (ax, ay, az), yaw)

    def step(self, ctx: NavContext, dt: float) -> Reference:
        return self.reference(ctx, ctx.now, dt)
