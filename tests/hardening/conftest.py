"""Fixtures of the hardening tests (the harness is in harness.py)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from harness import Autopilot, FakeSim

from qspse.stack import free_instance


@pytest.fixture
def scripted(tmp_path):
    """(FakeSim, Autopilot): the real autopilot against frames the test writes; the autopilot must survive."""
    i = free_instance()
    sim = FakeSim(i)
    ap = Autopilot(tmp_path, i)
    try:
        sim.wait_autopilot()
        yield sim, ap
        assert ap.alive(), ap.log()
    finally:
        ap.close()
        sim.close()
