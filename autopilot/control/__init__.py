"""Control laws of the autopilot (pure code): one Controller interface, several laws.

`make_controller(name, model, gains)` builds a law by name; `gain_defaults(name)` lists its
tunable gains keyed by MAVLink parameter name, the keys `gains` accepts.
"""
from __future__ import annotations

from typing import Callable

from common.airframe import VehicleModel
from common.param_def import ParamDef, real_param
from autopilot.control.base import Command, Controller, Measurement, Reference
from autopilot.control.energy import energy_defaults, make_energy
from autopilot.control.pid_lqr import make_pid_lqr, pid_lqr_defaults
from autopilot.control.sliding_mode import lsmc_defaults, make_lsmc, make_nftsmc, nftsmc_defaults

_LAWS: dict[str, tuple[Callable, Callable[[], dict[str, float]]]] = {
    "nftsmc": (make_nftsmc, nftsmc_defaults),
    "pid-lqr": (make_pid_lqr, pid_lqr_defaults),
    "energy": (make_energy, energy_defaults),
    "lsmc": (make_lsmc, lsmc_defaults),
}
CONTROLLER_NAMES = tuple(_LAWS)
DEFAULT_CONTROLLER = "nftsmc"


def _law(name: str) -> tuple[Callable, Callable[[], dict[str, float]]]:
    """The (factory, defaults) pair of a law; ValueError naming the known laws otherwise."""
    try:
        return _LAWS[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLER_NAMES)}") from None


def make_controller(name: str, model: VehicleModel, gains: dict[str, float] | None = None) -> Controller:
    """Build controller `name` for a vehicle described by `model` (airframe and declared payload; load mass unused
    except by 'pid-lqr' and 'energy', which the paper gives the mass), gains overriding defaults."""
    return _law(name)[0](model, gains)


def gain_defaults(name: str) -> dict[str, float]:
    """Every tunable gain of controller `name`, keyed by MAVLink parameter name (<= 16 chars)."""
    return _law(name)[1]()


def gain_params(name: str) -> tuple[ParamDef, ...]:
    """The declarations (unit, range, description) of controller `name`'s gains."""
    out = []
    for gain, default in gain_defaults(name).items():
        lo, hi = (0.0, max(1e4, 10.0 * default)) if default >= 0 else (10.0 * default, 0.0)
        out.append(real_param(gain, default, lo, hi, "", f"{name} gain"))
    return tuple(out)


__all__ = ["CONTROLLER_NAMES", "DEFAULT_CONTROLLER", "Command", "Controller", "Measurement",
           "Reference", "gain_defaults", "gain_params", "make_controller"]
