"""Fixtures: the simulator and the autopilot of one free instance (qspse.stack), stopped after each test."""

from __future__ import annotations

import pytest

from qspse.stack import Stack


@pytest.fixture
def make_stack(tmp_path):
    """Start qspse.stack's simulator + autopilot at a lockstep speed, with extra autopilot arguments."""
    stacks = []

    def make(speed: str, ap_args: tuple[str, ...] = ()) -> Stack:
        stack = Stack(tmp_path, speed=speed, ap_args=ap_args).start()
        stacks.append(stack)
        return stack

    yield make
    for stack in stacks:
        stack.stop()
