"""Every parameter's metadata as PX4's parameter-metadata JSON (the file QGroundControl reads), generated
from the declarations: ``python -m autopilot.params.metadata [--out FILE]``.

Format (PX4's ``parameters.json``, Tools/px4params): ``{"version": 1, "uid": ..., "scope": "Firmware",
"parameters": [{"name", "type" ("Float" / "Int32"), "default", "min", "max", "units", "shortDesc",
"longDesc", "group", "decimalPlaces" (Float), "values" ([{"value", "description"}], enumerations)}]}``.
The item fields are those of MAVLink's component-metadata schema (``parameter.schema.json``); ``uid``
is a CRC-32 of the parameter list, so a ground station caching by uid sees any change.
"""

from __future__ import annotations

import argparse
import json
import sys
import zlib
from typing import Any

from autopilot.control import CONTROLLER_NAMES, gain_params
from autopilot.param_binding import register_gains
from common.param_def import ParamDef
from common.param_encoding import INT32

from .declarations import declaring_module
from .store import ParamStore

VERSION = 1
SCOPE = "Firmware"


def _decimals(d: ParamDef) -> int:
    """Decimal places that show the default and the range exactly (2 to 6)."""
    places = 2
    for v in (d.default, d.min, d.max):
        text = f"{v:.6f}".rstrip("0")
        places = max(places, len(text.split(".")[1]) if "." in text else 0)
    return min(places, 6)


def _gain_law(name: str) -> str:
    """The first control law with gain `name` ('' if none)."""
    return next((law for law in CONTROLLER_NAMES if any(g.name == name for g in gain_params(law))), "")


def parameter_metadata(d: ParamDef) -> dict[str, Any]:
    """One parameter's entry."""
    where = declaring_module(d.name)
    if where is not None:
        module, group = where
    else:
        law = _gain_law(d.name)
        module, group = "autopilot.control", f"Controller gains ({law})" if law else "Controller gains"
    integer = d.type == INT32
    entry: dict[str, Any] = {
        "name": d.name,
        "type": "Int32" if integer else "Float",
        "default": int(d.default) if integer else float(d.default),
        "group": group,
        "shortDesc": d.description,
        "longDesc": f"{d.description}. Read by {module}.",
        "min": int(d.min) if integer else float(d.min),
        "max": int(d.max) if integer else float(d.max),
    }
    if d.unit:
        entry["units"] = d.unit
    if not integer:
        entry["decimalPlaces"] = _decimals(d)
    if d.values:
        entry["values"] = [{"value": v, "description": text} for v, text in d.values.items()]
    return entry


def metadata(store: ParamStore | None = None) -> dict[str, Any]:
    """The metadata of every parameter of `store` (default: the built-ins and every law's gains, as the
    autopilot boots), in wire-index order."""
    if store is None:
        store = ParamStore()
        register_gains(store)
    params = [parameter_metadata(d) for d in store.definitions()]
    uid = zlib.crc32(json.dumps(params, sort_keys=True).encode())
    return {"version": VERSION, "uid": uid, "scope": SCOPE, "parameters": params}


def main(argv: list[str] | None = None) -> int:
    """Write the metadata JSON to --out (default: stdout)."""
    ap = argparse.ArgumentParser(prog="python -m autopilot.params.metadata", description=__doc__.split("\n")[0])
    ap.add_argument("--out", help="file to write (default: standard output)")
    args = ap.parse_args(argv)
    text = json.dumps(metadata(), indent=2) + "\n"
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
