"""The tlog's file with a size cap: past `QSP_TLOG_MAX_MB` it rotates (the full file becomes `<name>.1`,
replacing an older one, and a new file starts), so the logs of one run never hold more than twice the cap.

Rotation happens between writes, and each write is whole records (`common.link.tlog.TlogWriter`), so
every file starts and ends on a record boundary; a killed process leaves its file readable to its last
whole record (the buffered writer hands whole buffers to the operating system).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import BinaryIO

from common.param_def import ParamDef, real_param

DEFAULT_MAX_MB = 256.0  #: MB per file by default: about 15 min of a lockstep run at full speed, hours in real time
PARAMS: tuple[ParamDef, ...] = (
    real_param(
        "QSP_TLOG_MAX_MB",
        DEFAULT_MAX_MB,
        0.0,
        100000.0,
        "MB",
        "Telemetry log size cap: past it the log rotates (one old file kept as <name>.1); 0: no cap",
    ),
)


class RotatingFile:
    """A binary file that rotates past max_bytes (0: never); write / flush / close as a file."""

    def __init__(self, path: str | Path, max_bytes: float = DEFAULT_MAX_MB * 1e6, buffering: int = -1) -> None:
        self.path = Path(path)
        self.max_bytes = max_bytes
        self.rotations = 0  #: files rotated so far
        self._buffering = buffering
        self._file: BinaryIO = open(self.path, "wb", buffering=buffering)
        self._size = 0

    def write(self, data: bytes) -> int:
        """Append data (whole records); rotate after it when the file is past the cap."""
        n = self._file.write(data)
        self._size += len(data)
        if 0 < self.max_bytes <= self._size:
            self._rotate()
        return n

    def _rotate(self) -> None:
        self._file.close()
        os.replace(self.path, self.path.with_name(self.path.name + ".1"))
        self._file = open(self.path, "wb", buffering=self._buffering)
        self._size = 0
        self.rotations += 1

    def flush(self) -> None:
        """Hand what is buffered to the operating system."""
        self._file.flush()

    def close(self) -> None:
        """Close the current file."""
        self._file.close()
