"""Closed-loop runs shared by the scenario tests: every (case, controller) flown once per session."""

from __future__ import annotations

from functools import cache

import pytest

from qspse.scenarios import scenario
from qspse.simulate import Trace, run


@cache
def flown(case: str, controller: str, setup: str = "paper") -> Trace:
    """The recorded run of one paper scenario with one controller (default gains) on a plant setup."""
    return run(scenario(case), controller, setup=setup)


@pytest.fixture
def fly():
    """Access to the cached runs: fly(case, controller[, setup]) -> Trace."""
    return flown
