"""OFFBOARD: follow SET_POSITION_TARGET_LOCAL_NED setpoints, extrapolated between them (world ENU)."""

from __future__ import annotations

import math

from autopilot.control.base import Reference, Vec3
from autopilot.navigator.context import NavContext, NavigatorMode
from autopilot.status import Setpoint
from autopilot.trajectory import wrap_pi
from common.param_def import ParamDef, real_param

ZERO: Vec3 = (0.0, 0.0, 0.0)

PARAMS: tuple[ParamDef, ...] = (real_param("COM_OF_LOSS_T", 1.0, 0.1, 60.0, "s", "Offboard setpoint loss timeout"),)


class SetpointInput:
    """The last offboard setpoint and when it came, on both clocks (s); fresh while either is within timeout."""

    def __init__(self) -> None:
        self.sp: Setpoint | None = None
        self.t = -math.inf  #: simulated s
        self.wall = -math.inf  #: wall s

    def take(self, sp: Setpoint, now: float, wall: float) -> None:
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
        self.yaw: float | None = None  #: rad

    def reference(self, ctx: NavContext, now: float, dt: float) -> Reference:
        """The reference at now (simulated s), dt s after the last frame."""
        sp, s = self.setpoints.sp, ctx.s
        assert sp is not None  # OFFBOARD is entered and kept only with fresh setpoints
        ctx.live = False
        age = min(max(0.0, now - self.setpoints.t), ctx.config.offboard_timeout)
        vel = sp.vel or ZERO
        acc = sp.acc or ZERO
        if sp.pos is not None:
            p = sp.pos
            pos = (
                p[0] + vel[0] * age + 0.5 * acc[0] * age * age,
                p[1] + vel[1] * age + 0.5 * acc[1] * age * age,
                p[2] + vel[2] * age + 0.5 * acc[2] * age * age,
            )
        else:
            base = self.pos if self.pos is not None else s.pos
            pos = (base[0] + vel[0] * dt, base[1] + vel[1] * dt, base[2] + vel[2] * dt)
        self.pos = pos
        yaw0 = self.yaw if self.yaw is not None else s.euler[2]
        if sp.yaw is not None:  # slewed at the yaw-rate limit: a yaw step would saturate the motors
            step = ctx.gen.limits.yaw_rate * dt
            yaw = wrap_pi(yaw0 + max(-step, min(step, wrap_pi(sp.yaw - yaw0))))
        else:
            yaw = wrap_pi(yaw0 + (sp.yaw_rate or 0.0) * dt)
        self.yaw = yaw
        return Reference(pos=pos, vel=vel, acc=acc, yaw=yaw)

    def step(self, ctx: NavContext, dt: float) -> Reference:
        return self.reference(ctx, ctx.now, dt)
