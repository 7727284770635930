"""One `qspse demo` run over the real processes, shared by the tests of this folder."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from qspse.stack import child_env, free_instance


@pytest.fixture(scope="session")
def demo_run(tmp_path_factory) -> tuple[int, str, Path, dict]:
    """(exit code, terminal output, output folder, summary.json) of `qspse demo --speed max` on a free instance."""
    out = tmp_path_factory.mktemp("demo") / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "qspse.cli",
            "demo",
            "--out",
            str(out),
            "--speed",
            "max",
            "--instance",
            str(free_instance()),
        ],
        capture_output=True,
        text=True,
        timeout=1200,
        env=child_env(),
    )
    summary_file = out / "summary.json"
    summary = json.loads(summary_file.read_text()) if summary_file.exists() else {}
    return proc.returncode, proc.stdout + proc.stderr, out, summary
