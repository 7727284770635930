"""Hold (POSCTL, AUTO.LOITER) and goto (DO_REPOSITION): fly to a point and stay."""

from __future__ import annotations

from autopilot.control.base import Reference, Vec3
from autopilot.navigator.context import NavContext, NavigatorMode


class Hold(NavigatorMode):
    """Brake to the stopping point (brake=True), or fly on to the current target, and hold there."""

    def __init__(self, brake: bool) -> None:
        super().__init__()
        self.brake = brake

    def enter(self, ctx: NavContext, airborne: bool) -> None:
        if self.brake and airborne:
            ctx.hold_here()


class Goto(NavigatorMode):
    """Fly to a point (m, ENU) at a speed (m/s, None: the limit) and yaw (rad, None: keep), then hold there."""

    def __init__(self, target: Vec3, yaw: float | None, speed: float | None) -> None:
        super().__init__()
        self.target, self.yaw, self.speed = target, yaw, speed

    def enter(self, ctx: NavContext, airborne: bool) -> None:
        ctx.goto(self.target, yaw=self.yaw, speed=self.speed)

    def step(self, ctx: NavContext, dt: float) -> Reference:
        ref = ctx.step(dt)
        self.done = ctx.gen.at_target(0.1)
        return ref
