"""The mypyc build: the compiled modules fly exactly as their source, and stale ones are kept out."""

from __future__ import annotations

import importlib
import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path

import numpy as np
import pytest

import sitl.physics.plant
from common.build import STALE_AFTER_S, compiled, compiled_modules, extension_of, unusable_extensions
from qspse.scenarios import scenario
from qspse.simulate import run
from qspse.stack import child_env

needs_build = pytest.mark.skipif(not compiled(), reason="running the source (QSPSE_PURE=1, or edited since the build)")

# flies case 2 (the adaptive force estimate at work) for 1.5 s; prints where the modules came from and the final row
FLY = """
import json, sys
from dataclasses import replace
from qspse.scenarios import scenario
from qspse.simulate import run
import sitl.physics.plant, autopilot.control.sliding_mode
from common.build import compiled
for law in ("nftsmc", "lsmc", "pid-lqr", "energy"):
    tr = run(replace(scenario("2"), duration=1.5), law)
    print(json.dumps([law, compiled(), sitl.physics.plant.__file__, autopilot.control.sliding_mode.__file__,
                      tr.data[-1].tolist()]))
"""


def test_missing_and_stale_extensions_are_found(tmp_path):
    ext = EXTENSION_SUFFIXES[0]
    fresh, bare, edited = (str(tmp_path / f"{n}.py") for n in ("fresh", "bare", "edited"))
    for src in (fresh, bare, edited):
        open(src, "w").close()
    for src in (fresh, edited):
        open(src[:-3] + ext, "w").close()
    t = os.path.getmtime(fresh)
    os.utime(fresh, (t + 0.5 * STALE_AFTER_S, t + 0.5 * STALE_AFTER_S))  # written just after: a wheel's order
    os.utime(edited, (t + 10.0, t + 10.0))
    assert unusable_extensions([fresh, bare, edited]) == ([bare], [edited])


@needs_build
def test_the_compiled_build_flies_every_law_exactly_as_the_source():
    assert sitl.physics.plant.__file__.endswith(tuple(EXTENSION_SUFFIXES))
    out = subprocess.run(
        [sys.executable, "-c", FLY], env=child_env(QSPSE_PURE="1"), capture_output=True, text=True, check=True
    ).stdout
    for line in out.splitlines():
        law, was_compiled, plant_file, law_file, last = json.loads(line)
        assert not was_compiled and plant_file.endswith("plant.py") and law_file.endswith("sliding_mode.py")
        here = run(replace(scenario("2"), duration=1.5), law).data[-1].tolist()
        assert np.array_equal(here, last, equal_nan=True), law  # bit for bit: the same C double arithmetic and libm


@needs_build
def test_every_listed_module_runs_compiled():
    for name in compiled_modules():
        assert importlib.import_module(name).__file__.endswith(tuple(EXTENSION_SUFFIXES)), name


def test_the_autopilot_says_at_start_which_build_it_runs(tmp_path):
    want = "(compiled)" if compiled() else "(Python source)"
    proc = subprocess.Popen(
        [sys.executable, "-m", "autopilot", "--instance", "191"],
        stderr=subprocess.PIPE,
        text=True,
        env=child_env(QSPSE_DATA_DIR=str(tmp_path)),
    )
    try:
        line = next(line for line in proc.stderr if "controller" in line)
    finally:
        proc.terminate()
        proc.wait(10)
    assert want in line, line


@needs_build
@pytest.mark.parametrize(
    "change, said",
    [("edit", "common/frames.py changed after it was compiled"), ("remove", "common/frames.py was not compiled")],
)
def test_a_stale_or_missing_extension_sends_every_module_to_its_source_with_a_warning(tmp_path, change, said):
    """A copy of the compiled packages, one source edited after its build (or its extension gone)."""
    root = Path(sitl.__file__).parent.parent
    for pkg in ("common", "sitl", "autopilot"):
        shutil.copytree(root / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__"))  # keeps mtimes
    for group in root.glob("*__mypyc*"):
        shutil.copy2(group, tmp_path)
    source = tmp_path / "common" / "frames.py"
    ext = Path(extension_of(str(source)))
    if change == "edit":
        later = ext.stat().st_mtime + 10.0
        os.utime(source, (later, later))
    else:
        ext.unlink()
    code = "import sitl.physics.plant as p, autopilot.app as a; print(p.__file__, a.__file__)"
    run = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
        env=child_env(PYTHONPATH=str(tmp_path)),
    )
    plant_file, app_file = run.stdout.split()
    assert plant_file == str(tmp_path / "sitl" / "physics" / "plant.py")
    assert app_file == str(tmp_path / "autopilot" / "app.py")
    assert said in run.stderr and run.stderr.count("RuntimeWarning") == 1
