"""One formulation, two number types: the math helpers a dual-form module uses, and its array form.

A control law or the plant's derivative is written once, in a module marked `DUAL_FORM = True`,
with operators (+ - * / % abs, comparisons, & |) and the helpers below only (no `if` on a
value, except `if anywhere(cond):` around work that changes nothing where cond is false; no
`and`/`or`/`not`, no in-place updates of inputs). Imported normally it runs on Python floats
(and mypyc compiles it: the helpers here are typed float); `array_form(name)` runs the same
source as plain Python with these helpers rebound to their numpy counterparts
(`common.numeric_array`), so every float becomes an array over vehicles
(shape (N,)), bit for bit the same arithmetic vehicle by vehicle.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
import os
import sys
from collections.abc import Callable
from types import ModuleType
from typing import Final

DUAL_FORM = True
_ARRAY_SUFFIX = "__array_form"
# math's functions mypyc has no primitive for, bound once: compiled, a call is then one C call of the
# function object, not a look-up of the name in the math module first (a third of the call's cost)
_ASIN: Final[Callable[[float], float]] = math.asin
_ATAN2: Final[Callable[[float, float], float]] = math.atan2
_HYPOT: Final[Callable[[float, float], float]] = math.hypot


def select(cond: bool, a: float, b: float) -> float:
    """a where cond holds, else b (numpy.where over vehicles)."""
    return a if cond else b


def anywhere(cond: bool) -> bool:
    """cond itself (numpy: whether it holds for any vehicle). The one `if` on a value a dual-form module may
    write, around work that changes nothing where cond is false (`if anywhere(replan): seg = select(replan,
    new, seg)`): skipping it when no vehicle needs it gives the same numbers in both forms."""
    return cond


def maximum(a: float, b: float) -> float:
    """The larger of a and b (numpy.maximum)."""
    return a if a > b else b


def minimum(a: float, b: float) -> float:
    """The smaller of a and b (numpy.minimum)."""
    return a if a < b else b


def clamp(x: float, lo: float, hi: float) -> float:
    """x limited to [lo, hi]: min(max(x, lo), hi)."""
    x = lo if lo > x else x
    return hi if hi < x else x


def safe_div(a: float, b: float) -> float:
    """a / b, and 0 where b == 0."""
    return a / b if b != 0.0 else 0.0


def zeros_like(a: float) -> float:
    """0.0 of a's shape."""
    return 0.0


def power(x: float, a: float) -> float:
    """x ** a for x >= 0 (C pow)."""
    return math.pow(x, a)


def power_pos(x: float, a: float) -> float:
    """x ** a for x >= 0 and a > 0, as exp(a log x) (0 at x = 0): within a few ulps of C pow and about
    1.5 times cheaper over arrays (libm's exp and log against its pow); the same numbers in both forms."""
    return math.exp(a * math.log(x)) if x > 0.0 else 0.0


def sqrt(x: float) -> float:
    """Square root."""
    return math.sqrt(x)


def sin(x: float) -> float:
    """Sine, rad."""
    return math.sin(x)


def cos(x: float) -> float:
    """Cosine, rad."""
    return math.cos(x)


def asin(x: float) -> float:
    """Arc sine, rad."""
    return _ASIN(x)


def atan2(y: float, x: float) -> float:
    """Four-quadrant arc tangent, rad."""
    return _ATAN2(y, x)


def hypot(x: float, y: float) -> float:
    """sqrt(x^2 + y^2)."""
    return _HYPOT(x, y)


def exp(x: float) -> float:
    """e ** x."""
    return math.exp(x)


def add_scaled(y: list[float], h: float, k: list[float]) -> list[float]:
    """y + h k entry by entry, a new list: a state advanced along its derivative (one array
    operation over a state of rows in the array form)."""
    # written out over the first 22 entries (a plant state has 22 or 23): a comprehension costs
    # ~10k more CPU instructions a step compiled, about 7 % of a closed-loop step
    out = [
        y[0] + h * k[0],
        y[1] + h * k[1],
        y[2] + h * k[2],
        y[3] + h * k[3],
        y[4] + h * k[4],
        y[5] + h * k[5],
        y[6] + h * k[6],
        y[7] + h * k[7],
        y[8] + h * k[8],
        y[9] + h * k[9],
        y[10] + h * k[10],
        y[11] + h * k[11],
        y[12] + h * k[12],
        y[13] + h * k[13],
        y[14] + h * k[14],
        y[15] + h * k[15],
        y[16] + h * k[16],
        y[17] + h * k[17],
        y[18] + h * k[18],
        y[19] + h * k[19],
        y[20] + h * k[20],
        y[21] + h * k[21],
    ]
    for i in range(22, len(y)):
        out.append(y[i] + h * k[i])
    return out


#: the helpers a dual-form module may use; common.numeric_array defines each for arrays
HELPERS = (
    "select",
    "anywhere",
    "maximum",
    "minimum",
    "clamp",
    "safe_div",
    "zeros_like",
    "power",
    "power_pos",
    "sqrt",
    "sin",
    "cos",
    "asin",
    "atan2",
    "hypot",
    "exp",
    "add_scaled",
)


def array_form(name: str) -> ModuleType:
    """Module `name` (marked DUAL_FORM) run from its source as plain Python over numpy arrays.

    Its helpers are rebound to `common.numeric_array`'s, and every function or class it imported
    from another dual-form module to that module's array form. Built once per process.
    """
    key = name + _ARRAY_SUFFIX
    if key in sys.modules:
        return sys.modules[key]
    scalar = importlib.import_module(name)
    if not getattr(scalar, "DUAL_FORM", False):
        raise ValueError(f"{name} is not a dual-form module")
    if name == __name__:
        return importlib.import_module("common.numeric_array")
    source = os.path.splitext(str(scalar.__file__))[0].split(".cpython")[0] + ".py"
    if not os.path.exists(source):
        source = os.path.join(os.path.dirname(str(scalar.__file__)), name.rsplit(".", 1)[-1] + ".py")
    spec = importlib.util.spec_from_file_location(key, source)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[key] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    for attr, value in list(vars(module).items()):
        origin = getattr(value, "__module__", None)
        if attr.startswith("__") or origin in (None, key) or not (callable(value)):
            continue
        owner = sys.modules.get(origin)
        if owner is not None and getattr(owner, "DUAL_FORM", False):
            setattr(module, attr, getattr(array_form(origin), getattr(value, "__name__", attr)))
    return module
