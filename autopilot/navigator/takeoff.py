"""AUTO.TAKEOFF: climb to the takeoff height; done within 0.2 m of it with the reference at rest."""

from __future__ import annotations

from autopilot.control.base import Reference
from autopilot.navigator.context import NavContext, NavigatorMode
from common.param_def import ParamDef, real_param

MIN_TAKEOFF_ALT = 0.5  #: m above home: lower takeoff targets are denied
TAKEOFF_DONE_TOL = 0.2  #: m, |measured height - target| when the takeoff is complete

PARAMS: tuple[ParamDef, ...] = (
    real_param("MIS_TAKEOFF_ALT", 3.0, 1.0, 50.0, "m", "Takeoff altitude above home (lifts the load off the ground)"),
)


class Takeoff(NavigatorMode):
    """Climb straight up to z (m, ENU); on the ground it waits for the motors (`lift_off`)."""

    def __init__(self, z: float) -> None:
        super().__init__()
        self.z: float | None = z  #: None once disarmed: nothing pending

    def enter(self, ctx: NavContext, airborne: bool) -> None:
        if airborne:
            z = self.z
            assert z is not None
            ctx.goto((ctx.gen.target[0], ctx.gen.target[1], z) if ctx.live else None, z)

    def retarget(self, ctx: NavContext, z: float) -> None:
        """A new NAV_TAKEOFF while taking off: the same climb to a new height (m, ENU)."""
        self.z = z
        if ctx.live:
            ctx.gen.set_target((ctx.gen.target[0], ctx.gen.target[1], z))

    def step(self, ctx: NavContext, dt: float) -> Reference:
        ref = ctx.step(dt)
        z = self.z
        if z is not None and not self.done and ctx.gen.at_target(0.05) and abs(ctx.s.pos[2] - z) < TAKEOFF_DONE_TOL:
            self.done = True
        return ref

    def pending_takeoff(self) -> float | None:
        return None if self.done else self.z

    def disarmed(self) -> None:
        super().disarmed()
        self.z = None


def lift_off(ctx: NavContext, z: float) -> None:
    """A takeoff from the ground starts: climb from the measured state straight up to z (m, ENU)."""
    ctx.live = False
    s = ctx.s
    ctx.goto((s.pos[0], s.pos[1], z))
