"""Fixtures: the simulator + autopilot processes of tests/integration, stopped after each test."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent.parent / "integration"))
sys.path.insert(0, str(Path(__file__).parent))
from stack import Stack


@pytest.fixture
def make_stack(tmp_path):
    """Start a stack with extra simulator / autopilot arguments; stopped at the end."""
    stacks = []

    def make(sim_args=(), ap_args=(), speed="max") -> Stack:
        stack = Stack(tmp_path, tuple(sim_args), tuple(ap_args), speed=speed).start()
        stacks.append(stack)
        return stack

    yield make
    for stack in stacks:
        stack.stop()
