"""AUTO.LAND: descend where the vehicle is at MPC_LAND_SPEED until the land detector says landed."""

from __future__ import annotations

from autopilot.control.base import Reference
from autopilot.navigator.context import NavContext, NavigatorMode


class Land(NavigatorMode):
    """The final descent, from the stopping point; started at once when airborne, else at the first flying frame."""

    def enter(self, ctx: NavContext, airborne: bool) -> None:
        if airborne:
            self.descending = True
            ctx.start_descent()

    def step(self, ctx: NavContext, dt: float) -> Reference:
        ref = ctx.step(dt)
        if not self.descending:
            self.descending = True
            ctx.start_descent()
        return ref

    def landed(self) -> None:
        super().landed()
        self.done = True
