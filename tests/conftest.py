"""Suite-wide: every process a test starts keeps its default logs and saved parameters in a temporary folder."""

import os

import pytest


@pytest.fixture(autouse=True, scope="session")
def _isolated_data_dir(tmp_path_factory):
    """Point $QSPSE_DATA_DIR (the autopilot's default tlog and parameter folder) at a session folder."""
    os.environ["QSPSE_DATA_DIR"] = str(tmp_path_factory.mktemp("qspse-data"))
    yield
