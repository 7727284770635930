"""The controller's parameters: QSP_CTRL (which law flies, its values from the control registry) and every
law's gains (declared by `autopilot.control.gain_params`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from autopilot.control import (
    CONTROLLER_NAMES,
    DEFAULT_CONTROLLER,
    gain_defaults,
    gain_params,
)
from autopilot.param_source import ParamSource
from common.param_def import ParamDef, enum_param

if TYPE_CHECKING:  # the store gathers this module's declarations: no import at run time
    from autopilot.params.store import ParamStore

#: QSP_CTRL value -> law name, in the registry's order
CONTROLLERS: dict[int, str] = dict(enumerate(CONTROLLER_NAMES))

PARAMS: tuple[ParamDef, ...] = (
    enum_param(
        "QSP_CTRL",
        CONTROLLER_NAMES.index(DEFAULT_CONTROLLER),
        CONTROLLERS,
        "Control law: " + ", ".join(f"{k} {v}" for k, v in CONTROLLERS.items()),
    ),
)


def controller_value(name: str) -> int:
    """The QSP_CTRL value of law `name` (ValueError naming the known laws otherwise)."""
    if name not in CONTROLLER_NAMES:
        raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLER_NAMES)}")
    return CONTROLLER_NAMES.index(name)


def controller_name(p: ParamSource) -> str:
    """The control law QSP_CTRL selects."""
    return CONTROLLERS[int(p["QSP_CTRL"])]


def gain_declarations() -> tuple[ParamDef, ...]:
    """Every law's gain declarations, each name once (laws may share gains), in the registry's order."""
    out: dict[str, ParamDef] = {}
    for name in CONTROLLER_NAMES:
        for d in gain_params(name):
            out.setdefault(d.name, d)
    return tuple(out.values())


def register_gains(store: ParamStore) -> None:
    """Register the gains of every control law in the store, so the parameter list a GCS
    fetched never changes when QSP_CTRL does."""
    for d in gain_declarations():
        if d.name not in store:
            store.register(d)


def controller_gains(p: ParamSource, name: str) -> dict[str, float]:
    """Gains of law `name` from the parameters (registered by register_gains)."""
    return {gain: float(p[gain]) for gain in gain_defaults(name)}
