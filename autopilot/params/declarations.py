"""Every built-in parameter, gathered from the modules that read them (in the store's wire order).

Each module declares its parameters next to the code that reads them, as a `PARAMS` tuple of
`common.param_def.ParamDef`: the controller choice (`autopilot.param_binding`), home
(`autopilot.home`), the takeoff (`autopilot.navigator.takeoff`), the position-control limits
(`autopilot.trajectory`), the mission's acceptance (`autopilot.navigator.mission`), the return
(`autopilot.navigator.rtl`), auto-disarm (`autopilot.commander.auto_disarm`), offboard
(`autopilot.navigator.offboard`) and the failsafes and geofence (`autopilot.commander.failsafe`).
The controllers' gains are registered after these (`autopilot.param_binding.register_gains`).
"""
from __future__ import annotations

from autopilot import home, param_binding, trajectory
from autopilot.commander import auto_disarm, failsafe
from autopilot.navigator import mission, offboard, rtl, takeoff
from common.param_def import ParamDef

_MODULES = (param_binding, home, takeoff, trajectory, mission, rtl, auto_disarm, offboard, failsafe)


def all_params() -> tuple[ParamDef, ...]:
    """The built-in parameters' declarations, in wire-index order (ValueError if a name is declared twice)."""
    out: list[ParamDef] = [d for module in _MODULES for d in module.PARAMS]
    seen: set[str] = set()
    for d in out:
        if d.name in seen:
            raise ValueError(f"parameter {d.name} is declared twice")
        seen.add(d.name)
    return tuple(out)


def group_of(name: str) -> str:
    """The group a built-in parameter is shown in (the module that declares it), '' if none does."""
    for module in _MODULES:
        if any(d.name == name for d in module.PARAMS):
            return GROUPS[module.__name__]
    return ""


GROUPS: dict[str, str] = {
    param_binding.__name__: "Controller", home.__name__: "Home", takeoff.__name__: "Mission",
    trajectory.__name__: "Multicopter Position Control", mission.__name__: "Mission",
    rtl.__name__: "Return Mode", auto_disarm.__name__: "Commander", offboard.__name__: "Commander",
    failsafe.__name__: "Commander",
}
