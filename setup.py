"""Build hook: the hot modules (physics, control laws, link layer, both frame paths) are compiled with mypyc.

QSPSE_PURE=1 at install time skips the compilation; the package then runs as plain Python.
Each package lists its compiled modules in `<package>/_compiled.py`, gathered by
common/build.py's `compiled_modules()` (one place, also read at run time).
"""

import os
import runpy

from setuptools import setup

build = runpy.run_path(os.path.join("common", "build.py"))
ext_modules = []
if os.environ.get("QSPSE_PURE", "") != "1":
    from mypyc.build import mypycify

    sources = [m.replace(".", "/") + ".py" for m in build["compiled_modules"](os.path.abspath("."))]
    ext_modules = mypycify(["--ignore-missing-imports", *sources], opt_level="3")
setup(ext_modules=ext_modules)
