"""Controllers of N vehicles stepped together (numpy over vehicles), from the laws' one formulation.

Every law is a dual-form kernel module (`autopilot.control.base.FormulatedLaw`,
`common.numeric`): `BatchLaw` runs that module's array form on the controllers' constants
stacked field by field into arrays of shape (N,), so vehicle i gets, operation for
operation, the command controller i would give. A new law written as a kernel runs in
campaigns unchanged. Arrays have the vehicle on the last axis; world ENU, body FLU, SI units.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from autopilot.control.base import Controller, FormulatedLaw, Reference
from common.numeric import array_form


def stack_constants(items: Sequence[Any]) -> Any:
    """N frozen-dataclass constants of one type as one instance of its array-form class: each float
    field an array (N,) (a float where every vehicle has the same value), each nested constants stacked
    alike, each flag (bool, str) shared."""
    first = items[0]
    cls = getattr(array_form(type(first).__module__), type(first).__name__)
    values = {}
    for f in dataclasses.fields(first):
        column = [getattr(c, f.name) for c in items]
        if dataclasses.is_dataclass(column[0]):
            values[f.name] = stack_constants(column)
        elif isinstance(column[0], (bool, str)):
            if any(v != column[0] for v in column):
                raise ValueError(f"a batch needs one value of {type(first).__name__}.{f.name}; got {set(column)}")
            values[f.name] = column[0]
        else:
            values[f.name] = np.array(column, dtype=float)
            bits = values[f.name].view(np.int64)
            if (bits == bits[0]).all():
                # one value, bit for bit, for every vehicle (most gains of a campaign): a float, so that the
                # kernel's arithmetic on constants alone is done once a step, not once per vehicle (the same
                # numbers, broadcast)
                values[f.name] = float(column[0])
    return cls(**values)


class BatchLaw:
    """N controllers of one law (any gains and vehicle models each) updated together."""

    def __init__(self, controllers: Sequence[FormulatedLaw]) -> None:
        kernels = {c.kernel for c in controllers}
        one_law = len(kernels) == 1 and len({c.name for c in controllers}) == 1
        if not one_law or not all(isinstance(c, FormulatedLaw) for c in controllers):
            raise ValueError(f"a batch needs controllers of one law; got {sorted({c.name for c in controllers})}")
        self.name = controllers[0].name
        self.n = len(controllers)
        self.has_estimates = controllers[0].has_estimates
        self._kernel = array_form(kernels.pop())
        # each law sets `constants` with its own type; the compiled base class does not declare it
        constants = [getattr(c, "constants") for c in controllers]  # noqa: B009 (not an attribute of the base)
        try:
            self.constants = stack_constants(constants)
        except ValueError as exc:
            raise ValueError(f"a batch needs controllers of one law: {exc}") from None
        self.reset()

    def reset(self) -> None:
        """Every controller's state cleared, as Controller.reset."""
        self.state = self._kernel.new_state(self.constants)

    def estimates(self) -> dict[str, np.ndarray]:
        """Cable force (N) and length (m) estimates of every vehicle, shape (N,); NaN for a law without."""
        force, length = self._kernel.estimates(self.constants, self.state)
        return {"cable_force": self._full(force), "cable_length": self._full(length)}

    def _full(self, value: Any) -> np.ndarray:
        """value as an array (N,): a kernel's result is a scalar where it does not depend on the vehicle."""
        return value if np.shape(value) == (self.n,) else np.full(self.n, value, dtype=float)

    def update(
        self,
        pos: np.ndarray,
        vel: np.ndarray,
        euler: np.ndarray,
        euler_rates: np.ndarray,
        swing: np.ndarray,
        has_swing: np.ndarray,
        ref: Reference,
        dt: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One step of every controller: thrusts (N,) in N and torques (3, N) in N m.

        pos, vel, euler (3, N) world ENU / rad; euler_rates (3, N) rad/s, the Euler angle
        derivatives the single controller derives from the gyro rates; swing (2, N) rad, used
        where has_swing (N,) holds; ref a Reference shared by all vehicles.
        """
        thrust, tx, ty, tz = self._kernel.step(
            self.constants,
            self.state,
            (*pos, *vel, *euler, *euler_rates, *swing),
            np.asarray(has_swing, dtype=bool),
            ref,
            dt,
        )
        full = self._full
        return full(thrust), np.array([full(tx), full(ty), full(tz)])


#: the batched forms of the laws (kept as names: one class for all)
BatchSlidingMode = BatchPidLqr = BatchEnergy = BatchController = BatchLaw


def batch_controller(controllers: Sequence[Controller]) -> BatchLaw:
    """The batched form of N controllers of one law; ValueError when the law has none or they differ."""
    kinds = {type(c) for c in controllers}
    laws = [c for c in controllers if isinstance(c, FormulatedLaw)]
    if not controllers or len(kinds) != 1 or len(laws) != len(controllers):
        raise ValueError(
            f"no batched form for {sorted(k.__name__ for k in kinds)}; batched: laws written as "
            "one kernel (nftsmc, lsmc, pid-lqr, energy)"
        )
    return BatchLaw(laws)
