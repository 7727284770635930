"""The navigator, as PX4 splits it: one small class per mode (takeoff, hold, goto, mission, RTL, land,
offboard), each with enter / step -> reference / done, over a shared trajectory generator."""

from autopilot.navigator.context import NavContext, NavigatorConfig, NavigatorMode
from autopilot.navigator.hold import Goto, Hold
from autopilot.navigator.land import Land
from autopilot.navigator.mission import MissionConfig, MissionNav
from autopilot.navigator.navigator import PARAMS, Navigator
from autopilot.navigator.offboard import Offboard, SetpointInput
from autopilot.navigator.rtl import Rtl, RtlPhase
from autopilot.navigator.takeoff import MIN_TAKEOFF_ALT, Takeoff

__all__ = [
    "MIN_TAKEOFF_ALT",
    "PARAMS",
    "Goto",
    "Hold",
    "Land",
    "MissionConfig",
    "MissionNav",
    "NavContext",
    "Navigator",
    "NavigatorConfig",
    "NavigatorMode",
    "Offboard",
    "Rtl",
    "RtlPhase",
    "SetpointInput",
    "Takeoff",
]
