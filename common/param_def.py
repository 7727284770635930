"""A parameter's declaration: name (<= 16 chars), MAV_PARAM_TYPE, default, range, unit, meaning.

Every parameter is declared once, next to the code that reads it; the store, the wire protocol
and the generated metadata all read these declarations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import isfinite

from common.param_encoding import INT32, REAL32

NAME_LEN = 16


@dataclass(frozen=True)
class ParamDef:
    """One parameter: name, MAV_PARAM_TYPE (INT32 or REAL32), default, range, unit, meaning."""

    name: str
    type: int
    default: float
    min: float
    max: float
    description: str
    unit: str = ""
    values: dict[int, str] = field(default_factory=dict)  # enum INT32: allowed values

    def __post_init__(self) -> None:
        if not 0 < len(self.name) <= NAME_LEN:
            raise ValueError(f"parameter name {self.name!r} must have 1..{NAME_LEN} characters")
        if self.type not in (INT32, REAL32):
            raise ValueError(f"{self.name}: type must be INT32 or REAL32")
        if self.check(self.default) is not None:
            raise ValueError(f"{self.name}: default {self.default} {self.check(self.default)}")

    def check(self, value: float) -> str | None:
        """Why value is refused for this parameter, or None when it is valid."""
        if not isfinite(value):
            return "is not a number"
        if self.type == INT32 and value != int(value):
            return "is not an integer"
        if self.values:
            if int(value) not in self.values:
                allowed = ", ".join(f"{k} {v}" for k, v in self.values.items())
                return f"is not one of {allowed}"
            return None
        if not self.min <= value <= self.max:
            return f"is outside [{self.min:g}, {self.max:g}]"
        return None


def real_param(name: str, default: float, lo: float, hi: float, unit: str, description: str) -> ParamDef:
    """A REAL32 parameter in [lo, hi] (unit as PX4 writes it: m, m/s, s, rad, N/m, ...)."""
    return ParamDef(name, REAL32, default, lo, hi, description, unit)


def int_param(name: str, default: int, lo: int, hi: int, unit: str, description: str) -> ParamDef:
    """An INT32 parameter in [lo, hi]."""
    return ParamDef(name, INT32, default, lo, hi, description, unit)


def enum_param(name: str, default: int, values: dict[int, str], description: str) -> ParamDef:
    """An INT32 parameter taking one of `values` (value -> meaning)."""
    return ParamDef(name, INT32, default, min(values), max(values), description, "", values)
