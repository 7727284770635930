"""What a configuration is built from: anything that answers `source[NAME]` with a parameter's value.

The `ParamStore` is one; `declared_defaults(declarations)` is another, holding every declared default
as the store would type it (int for INT32, float32-rounded for REAL32), so a configuration built from
the defaults is the one the vehicle boots with. Both raise KeyError on an undeclared name.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

from common.param_def import ParamDef
from common.param_encoding import INT32, float32


class ParamSource(Protocol):
    """Parameter values by name (KeyError for an undeclared name)."""

    def __getitem__(self, name: str) -> float: ...


def typed_value(d: ParamDef, value: float) -> float:
    """value as the parameter's Python type: int for INT32, float rounded to float32 for REAL32."""
    return int(value) if d.type == INT32 else float32(value)


def declared_defaults(declarations: Iterable[ParamDef]) -> dict[str, float]:
    """Every declared parameter at its default, typed as the store holds it."""
    return {d.name: typed_value(d, d.default) for d in declarations}


def names(declarations: Iterable[ParamDef]) -> frozenset[str]:
    """The names of these declarations."""
    return frozenset(d.name for d in declarations)
