"""The `qspse` command: each subcommand lives in its own module under qspse.commands."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from types import ModuleType

import qspse.commands


def _command_modules() -> dict[str, ModuleType]:
    """Map subcommand name to its module (a module defines HELP, add_arguments, run)."""
    modules = {}
    for info in pkgutil.iter_modules(qspse.commands.__path__):
        module = importlib.import_module(f"qspse.commands.{info.name}")
        modules[info.name.replace("_", "-")] = module
    return modules


def main(argv: list[str] | None = None) -> int:
    """Parse argv and run the chosen subcommand; returns the exit code."""
    parser = argparse.ArgumentParser(prog="qspse", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for name, module in sorted(_command_modules().items()):
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    args = parser.parse_args(argv)
    return int(args.run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
