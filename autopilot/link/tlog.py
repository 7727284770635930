"""Telemetry log in the .tlog format: each MAVLink packet preceded by its time (uint64 big-endian us)."""
from __future__ import annotations

import struct
from typing import BinaryIO, Iterable

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Appends packets to a binary file, one write and flush per batch (flushed as written)."""

    def __init__(self, file: BinaryIO) -> None:
        self.file = file

    def write(self, time_us: int, packets: Iterable[bytes]) -> None:
        """Log packets (raw MAVLink bytes, one message each) stamped with time_us (us)."""
        stamp = _STAMP.pack(max(0, int(time_us)))
        self.file.write(b"".join(stamp + bytes(p) for p in packets))
        self.file.flush()

    def close(self) -> None:
        """Close the file."""
        self.file.close()
