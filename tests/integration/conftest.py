"""Fixtures: the three-process stack on a free instance, stopped after each test."""

import pytest

from tests.integration.stack import Stack


@pytest.fixture
def make_stack(tmp_path):
    """Start a stack with extra simulator / autopilot arguments; stopped at the end."""
    stacks = []

    def make(sim_args=(), ap_args=()) -> Stack:
        stack = Stack(tmp_path, tuple(sim_args), tuple(ap_args)).start()
        stacks.append(stack)
        return stack

    yield make
    for stack in stacks:
        stack.stop()
