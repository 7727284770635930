"""Parameter store: typed values with range checks, extra parameters registered at start, persistence.

API: ``ParamStore(definitions=None, path=None)`` (None: every built-in declaration, ``all_params()``).
- ``register(declaration)`` / ``register_float(name, default, min, max, description, unit="")``
  add a parameter at start (e.g. every gain of ``autopilot.control.gain_params(name)``); a value
  saved earlier for it is applied on registration (a refused one gives a warning string).
- ``get(name)`` / ``store[name]`` (int for INT32, float32-rounded float for REAL32; KeyError for
  an undeclared name), ``definition(name)``, ``definitions()``, ``index(name)``, ``name_at(index)``,
  ``len(store)``, ``names()``; ``home()`` and ``fence()`` (built by the modules declaring them).
- ``set(name, value) -> str | None``: None when stored, else why it was refused (the old
  value stays). Stored changes are saved to ``path`` at once and callbacks given to
  ``subscribe(fn(name, value))`` are called.
- ``load() -> list[str]``: reads ``path`` (JSON ``{"params": {name: value}}``, the values
  that differ from their defaults), applies valid values and returns warnings for the rest;
  an unreadable file is renamed ``<path>.corrupt`` so nothing is lost.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from autopilot.commander.failsafe import fence_from_params
from autopilot.home import home_from_params
from autopilot.param_source import typed_value as _typed
from autopilot.persist import read_json, write_json_atomically
from common.geo import Home
from common.mission_items import Fence
from common.param_def import ParamDef
from common.param_encoding import REAL32

from .declarations import all_params


class ParamStore:
    """All parameters of one autopilot instance, in a fixed order (the wire index)."""

    def __init__(self, definitions: tuple[ParamDef, ...] | None = None, path: str | Path | None = None) -> None:
        self.path = Path(path) if path is not None else None
        self._defs: dict[str, ParamDef] = {}
        self._values: dict[str, float] = {}
        self._order: list[str] = []
        self._saved: dict[str, float] = {}  # loaded from file, for parameters not registered yet
        self._subscribers: list[Callable[[str, float], None]] = []
        for d in all_params() if definitions is None else definitions:
            self._add(d)

    # -- definitions ---------------------------------------------------------------------
    def _add(self, d: ParamDef) -> str | None:
        """Add a definition; returns a warning when a saved value for it is refused."""
        if d.name in self._defs:
            raise ValueError(f"parameter {d.name} is defined twice")
        self._defs[d.name] = d
        self._order.append(d.name)
        self._values[d.name] = _typed(d, d.default)
        if d.name not in self._saved:
            return None
        saved = self._saved.pop(d.name)
        why = d.check(saved) if isinstance(saved, (int, float)) else "is not a number"
        if why is None:
            self._values[d.name] = _typed(d, saved)
            return None
        return f"saved {d.name} = {saved!r} {why}; default {d.default:g} used"

    def register(self, d: ParamDef) -> str | None:
        """Add a declared parameter; returns a warning if its saved value is refused (ValueError if the name
        is taken)."""
        return self._add(d)

    def register_float(
        self, name: str, default: float, min: float, max: float, description: str, unit: str = ""
    ) -> str | None:
        """Add a REAL32 parameter; returns a warning if its saved value is refused.

        ValueError if the name is taken or too long, or the default is out of range.
        """
        return self._add(ParamDef(name, REAL32, default, min, max, description, unit))

    def definition(self, name: str) -> ParamDef:
        """Definition of the parameter (KeyError if unknown)."""
        return self._defs[name]

    def definitions(self) -> list[ParamDef]:
        """Every declaration, in wire-index order."""
        return [self._defs[n] for n in self._order]

    def names(self) -> list[str]:
        """Parameter names in wire-index order."""
        return list(self._order)

    def index(self, name: str) -> int:
        """Wire index of the parameter (KeyError if unknown)."""
        if name not in self._defs:
            raise KeyError(name)
        return self._order.index(name)

    def name_at(self, index: int) -> str:
        """Parameter name at wire index (IndexError if out of range)."""
        if not 0 <= index < len(self._order):
            raise IndexError(index)
        return self._order[index]

    def __len__(self) -> int:
        return len(self._order)

    def __contains__(self, name: str) -> bool:
        return name in self._defs

    # -- values --------------------------------------------------------------------------
    def get(self, name: str) -> float:
        """Current value (int for INT32, float for REAL32); KeyError if unknown."""
        return self._values[name]

    __getitem__ = get

    def set(self, name: str, value: float) -> str | None:
        """Store value; None when done, else the reason it was refused (old value kept)."""
        d = self._defs.get(name)
        if d is None:
            return f"unknown parameter {name}"
        why = d.check(value)
        if why is not None:
            return f"{name} = {value:g} {why}"
        new = _typed(d, value)
        if new == self._values[name]:
            return None
        self._values[name] = new
        self.save()
        for fn in self._subscribers:
            fn(name, new)
        return None

    def subscribe(self, fn: Callable[[str, float], None]) -> None:
        """Call fn(name, value) after each stored change."""
        self._subscribers.append(fn)

    def home(self) -> Home:
        """Home from QSP_HOME_* (`autopilot.home.home_from_params`)."""
        return home_from_params(self)

    def fence(self) -> Fence:
        """The geofence from GF_MAX_* (`autopilot.commander.failsafe.fence_from_params`)."""
        return fence_from_params(self)

    # -- persistence ---------------------------------------------------------------------
    def save(self) -> None:
        """Write the non-default values to path (atomically); nothing without a path."""
        if self.path is None:
            return
        changed = {
            n: self._values[n] for n in self._order if self._values[n] != _typed(self._defs[n], self._defs[n].default)
        }
        changed.update(self._saved)
        write_json_atomically(self.path, {"params": changed})

    def load(self) -> list[str]:
        """Apply the values saved in path; returns warnings about values not applied."""
        if self.path is None:
            return []
        saved, why = read_json(self.path, "params", dict, "parameter")
        if saved is None:
            return [why + ", defaults used"] if why else []
        warnings = []
        for name, value in saved.items():
            d = self._defs.get(name)
            if d is None:
                self._saved[name] = value  # registered later, or kept for another build
                continue
            why = d.check(value) if isinstance(value, (int, float)) else "is not a number"
            if why is not None:
                warnings.append(f"saved {name} = {value!r} {why}; default {d.default:g} used")
                continue
            self._values[name] = _typed(d, value)
        return warnings
