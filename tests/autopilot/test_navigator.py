"""Navigator modes on their own: enter / step -> reference / done, against an ideal vehicle."""

from autopilot.navigator import (
    Goto,
    Hold,
    Land,
    Navigator,
    NavigatorConfig,
    Rtl,
    RtlPhase,
    Takeoff,
)
from autopilot.params import ParamStore
from autopilot.status import VehicleState

DT = 0.01


def navigator_at(pos=(0.0, 0.0, 2.0), home=(0.0, 0.0, 0.15)) -> Navigator:
    nav = Navigator(NavigatorConfig.from_params(ParamStore()))  # the vehicle's configuration
    nav.ctx.state, nav.ctx.home = VehicleState(0.0, pos, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), home
    return nav


def fly(nav: Navigator, seconds: float, until=None):
    """Step the active mode; the vehicle follows the reference exactly."""
    ref, t = None, nav.ctx.state.t
    for _ in range(round(seconds / DT)):
        t += DT
        ref = nav.step(t, DT)
        nav.ctx.state = VehicleState(t, ref.pos, ref.vel, (0.0, 0.0, ref.yaw))
        if until is not None and until():
            break
    return ref


def test_rtl_climbs_returns_then_descends():
    nav = navigator_at(pos=(6.0, -4.0, 2.0))
    rtl = Rtl()
    nav.activate(rtl, airborne=True)
    assert rtl.phase == RtlPhase.CLIMB and not nav.descending
    top = nav.config.rtl_alt + 0.15
    assert fly(nav, 30.0, until=lambda: rtl.phase == RtlPhase.RETURN).pos[2] > top - 0.1
    ref = fly(nav, 30.0, until=lambda: rtl.phase == RtlPhase.LAND)
    assert abs(ref.pos[0]) < 0.1 and abs(ref.pos[1]) < 0.1 and nav.descending
    ref = fly(nav, 2.0)
    assert -nav.config.limits.land_speed - 1e-9 <= ref.vel[2] < 0.0  # descending at the landing speed
    nav.landed()
    assert rtl.done and not nav.descending


def test_takeoff_is_done_at_its_height():
    nav = navigator_at()
    takeoff = Takeoff(3.0)
    nav.activate(takeoff, airborne=True)
    fly(nav, 20.0, until=lambda: takeoff.done)
    assert takeoff.done and abs(nav.ctx.state.pos[2] - 3.0) < 0.2 and nav.pending_takeoff() is None


def test_takeoff_on_the_ground_waits_and_disarm_drops_it():
    nav = navigator_at(pos=(0.0, 0.0, 0.15))
    nav.activate(Takeoff(2.0), airborne=False)
    assert nav.pending_takeoff() == 2.0
    nav.disarmed()
    assert nav.pending_takeoff() is None


def test_goto_then_hold_brakes_short_of_the_target():
    nav = navigator_at()
    goto = Goto((4.0, 0.0, 2.0), None, 1.0)
    nav.activate(goto, airborne=True)
    ref = fly(nav, 1.0)
    assert 0.0 < ref.vel[0] <= 1.0 + 1e-9  # the requested speed
    fly(nav, 20.0, until=lambda: goto.done)
    assert goto.done and abs(nav.ctx.state.pos[0] - 4.0) < 0.1
    nav.activate(Goto((20.0, 0.0, 2.0), None, None), airborne=True)
    fly(nav, 3.0)
    nav.activate(Hold(brake=True), airborne=True)
    stop = nav.gen.target
    assert stop[0] < 20.0
    fly(nav, 10.0)
    assert abs(nav.ctx.state.pos[0] - stop[0]) < 0.05


def test_land_descends_from_where_it_is():
    nav = navigator_at(pos=(1.0, 2.0, 3.0))
    nav.activate(Land(), airborne=True)
    assert nav.descending
    ref = fly(nav, 3.0)
    assert abs(ref.pos[0] - 1.0) < 1e-6 and abs(ref.pos[1] - 2.0) < 1e-6 and ref.pos[2] < 2.0
