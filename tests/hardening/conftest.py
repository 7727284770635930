"""Fixtures of the hardening tests (the harness is in harness.py)."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from harness import Autopilot, FakeSim  # noqa: E402
from qspse.stack import free_instance  # noqa: E402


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


@pytest.fixture
def gcs_port():
    """The GCS link port of an instance (for raw bytes)."""
    return lambda i: ("127.0.0.1", GCS_LOCAL_BASE + i)
