"""Telemetry log in the .tlog format: each MAVLink packet preceded by its time (uint64 big-endian us)."""

from __future__ import annotations

import struct
from collections.abc import Iterable
from typing import BinaryIO, Final

_STAMP = struct.Struct(">Q")
_pack_stamp: Final = _STAMP.pack  #: bound once (a module constant: no lookup per record)


class TlogWriter:
    """Appends packets to a binary file; flushed at every write, or by `flush()` when flush_each is False."""

    def __init__(self, file: BinaryIO, flush_each: bool = True) -> None:
        """flush_each False: the owner calls flush() before it waits for input (one write syscall per wake-up)."""
        self.file = file
        self.flush_each = flush_each
        self._write = file.write  #: bound once: every record is one call

    def write(self, time_us: int, packets: Iterable[bytes]) -> None:
        """Log packets (raw MAVLink bytes, one message each) stamped with time_us (us)."""
        stamp = _pack_stamp(max(0, int(time_us)))
        self._write(stamp + stamp.join(packets))  # every packet behind its stamp
        if self.flush_each:
            self.file.flush()

    def flush(self) -> None:
        """Hand everything written so far to the operating system."""
        self.file.flush()

    def close(self) -> None:
        """Close the file."""
        self.file.close()
