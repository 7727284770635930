"""Suite-wide: the `process` marker, and a temporary data folder for every process a test starts.

`process` marks the tests that start real processes (simulator, autopilot, ground station, `qspse`,
MAVProxy, MAVSDK) and talk to them over loopback UDP; the rest are fast tests of the pure cores.
`pytest -m "not process"` runs the fast ones, `pytest -m process` the others. The marker is set
here, from where a test lives and what it does, so a new test needs no decoration:

- every test under tests/integration, tests/interop and tests/demo, and in any test_process.py;
- a test that uses a fixture which starts processes (`PROCESS_FIXTURES`);
- a test whose body uses `subprocess`, or calls a helper of its module that does.

Children that tests start get their environment from `qspse.stack.child_env` (unbuffered output).
The suite's numpy runs as the campaign's workers do (`common.numpy_env.NUMPY_ENV`, applied here before numpy
is first imported): on a CPU with AVX-512 its vector loops are not libm's, and the tests that compare the batch
forms with the scalar ones bit for bit would read the CPU, not the code.
"""

from __future__ import annotations

import ast
import inspect
import os
import textwrap
from functools import cache
from pathlib import Path

import pytest

from common.numpy_env import NUMPY_ENV

os.environ.update(NUMPY_ENV)

HERE = Path(__file__).parent
PROCESS_FOLDERS = ("integration", "interop", "demo")
PROCESS_FILES = ("test_process.py",)
PROCESS_FIXTURES = {"make_stack", "stack", "demo_run"}


@cache
def _spawning_helpers(path: Path) -> frozenset[str]:
    """Names of the module-level functions of a test file whose body uses subprocess."""
    tree = ast.parse(path.read_text())
    return frozenset(
        node.name
        for node in tree.body
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("test") and _uses_subprocess(node, set())
    )


def _uses_subprocess(node: ast.AST, helpers: set[str] | frozenset[str]) -> bool:
    for sub in ast.walk(node):
        if isinstance(sub, ast.Name) and (sub.id == "subprocess" or sub.id in helpers):
            return True
        if isinstance(sub, ast.alias) and sub.name == "subprocess":
            return True
    return False


def starts_processes(item: pytest.Item) -> bool:
    """Whether a collected test starts real processes (the rules in this module's docstring)."""
    path = Path(str(item.path))
    rel = path.relative_to(HERE).parts if path.is_relative_to(HERE) else path.parts
    if rel[0] in PROCESS_FOLDERS or path.name in PROCESS_FILES:
        return True
    if PROCESS_FIXTURES & set(getattr(item, "fixturenames", ())):
        return True
    function = getattr(item, "function", None)
    if function is None:
        return False
    try:
        source = inspect.getsource(function)
    except (OSError, TypeError):
        return False
    tree = ast.parse(textwrap.dedent(source))
    return _uses_subprocess(tree, _spawning_helpers(path))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if starts_processes(item):
            item.add_marker(pytest.mark.process)


@pytest.fixture(autouse=True, scope="session")
def _isolated_data_dir(tmp_path_factory):
    """Point $QSPSE_DATA_DIR (the autopilot's default tlog and parameter folder) at a session folder."""
    os.environ["QSPSE_DATA_DIR"] = str(tmp_path_factory.mktemp("qspse-data"))
    yield
