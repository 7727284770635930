"""Small JSON files the autopilot keeps across restarts (parameters, the mission), written atomically."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any


def write_json_atomically(path: Path, data: Any) -> None:
    """Write data as JSON to path so that a crash leaves either the old file or the new one, whole."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1, sort_keys=True)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read_json(path: Path, key: str, kind: type, what: str) -> tuple[Any, str | None]:
    """data[key] of the JSON file at path, which must be a kind; (None, None) if there is no file. An
    unreadable file is moved aside to <name>.corrupt: (None, a warning naming what was lost)."""
    if not path.exists():
        return None, None
    try:
        value = json.loads(path.read_text())[key]
        if not isinstance(value, kind):
            raise ValueError(f"{key!r} is not a {kind.__name__}")
    except (ValueError, KeyError, TypeError) as e:
        bad = path.with_name(path.name + ".corrupt")
        os.replace(path, bad)
        return None, f"{what} file {path} unreadable ({e}); moved to {bad}"
    return value, None
