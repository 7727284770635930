"""Which modules mypyc compiles at install (setup.py), and whether this process runs them compiled.

Each top-level package lists its own compiled modules in `<package>/_compiled.py` (data only);
`compiled_modules()` gathers them. An extension module older than its source (the source edited
or checked out after the build) would run stale code: then, as when a listed module has no
extension, every listed module
runs from its source, with a warning, until `pip install -e .` compiles again. QSPSE_PURE=1 in
the environment picks the source too (at install time it skips the compilation).
"""

from __future__ import annotations

import glob
import os
import runpy
import sys
import warnings
from importlib.machinery import (
    BYTECODE_SUFFIXES,
    EXTENSION_SUFFIXES,
    SOURCE_SUFFIXES,
    FileFinder,
    SourceFileLoader,
    SourcelessFileLoader,
)

#: a source this much newer than its extension is an edit, not the order a wheel's files were written in
STALE_AFTER_S = 2.0
_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # the folder holding the top-level packages
_state: bool | None = None


def extension_of(source: str) -> str | None:
    """The compiled extension module beside a .py source, or None."""
    stem = source[: -len(".py")]
    return next((stem + s for s in EXTENSION_SUFFIXES if os.path.exists(stem + s)), None)


def unusable_extensions(sources: list[str]) -> tuple[list[str], list[str]]:
    """(sources with no extension beside them, sources newer than their extension), as paths."""
    missing, stale = [], []
    for src in sources:
        ext = extension_of(src)
        if ext is None:
            missing.append(src)
        elif os.path.getmtime(src) > os.path.getmtime(ext) + STALE_AFTER_S:
            stale.append(src)
    return missing, stale


def compiled_modules(root: str = _ROOT) -> list[str]:
    """Every compiled module's dotted name, from the `_compiled.py` lists of the packages under root."""
    names: list[str] = []
    for listing in sorted(glob.glob(os.path.join(root, "*", "_compiled.py"))):
        names.extend(runpy.run_path(listing)["COMPILED"])
    return names


def _sources() -> list[str]:
    return [os.path.join(_ROOT, *m.split(".")) + ".py" for m in compiled_modules()]


def _run_from_source(folders: set[str]) -> None:
    """Make the import system load these folders' modules from .py files only (no extensions)."""
    for folder in folders:
        sys.path_importer_cache[folder] = FileFinder(
            folder, (SourceFileLoader, SOURCE_SUFFIXES), (SourcelessFileLoader, BYTECODE_SUFFIXES)
        )


def compiled() -> bool:
    """True when this process runs the compiled modules; decided once, before the first of them is imported."""
    global _state
    if _state is None:
        sources = _sources()
        missing, stale = unusable_extensions(sources)
        pure = os.environ.get("QSPSE_PURE", "") == "1"
        _state = not missing and not stale and not pure
        if not _state and len(missing) < len(sources):  # some extensions exist: keep them out
            if (stale or missing) and not pure:
                why = (
                    f"{os.path.relpath(stale[0], _ROOT)} changed after it was compiled"
                    if stale
                    else f"{os.path.relpath(missing[0], _ROOT)} was not compiled"
                )
                warnings.warn(
                    f"{why}: running the Python source of the compiled modules (`pip install -e .` compiles again)",
                    RuntimeWarning,
                    stacklevel=2,
                )
            _run_from_source({os.path.dirname(s) for s in sources})
    return _state


def build_name() -> str:
    """What this process runs, for its start-up log: 'compiled' or 'Python source'."""
    return "compiled" if compiled() else "Python source"
