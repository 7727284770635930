"""Telemetry log in the .tlog format: each MAVLink packet preceded by its time (uint64 big-endian us)."""

from __future__ import annotations

import struct
from collections.abc import Iterable
from typing import BinaryIO, Final

_STAMP = struct.Struct(">Q")
_pack_stamp: Final = _STAMP.pack  #: bound once (a module constant: no lookup per record)


#: bytes of records held before they are written whatever the owner's flushes (bounded memory, and a file capped
#: between writes, `autopilot.tlog_file`, overshoots its cap by at most this and one record)
PENDING_BYTES: Final = 1024


class TlogWriter:
    """Appends packets to a binary file; flushed at every write, or by `flush()` when flush_each is False
    (the records are then held and written together at the flush: one file write per wake-up, not per record)."""

    def __init__(self, file: BinaryIO, flush_each: bool = True) -> None:
        """flush_each False: the owner calls flush() before it waits for input (one write syscall per wake-up)."""
        self.file = file
        self.flush_each = flush_each
        self._write = file.write  #: bound once
        self._pending: list[bytes] = []  #: records not yet written (flush_each False) ...
        self._pending_bytes = 0  #: ... and their size
        self._stamp_us = -1  #: the time of the last stamp packed, us ...
        self._stamp = _pack_stamp(0)  #: ... and its bytes (a time before 0 is stamped 0)

    def write(self, time_us: int, packets: Iterable[bytes]) -> None:
        """Log packets (raw MAVLink bytes, one message each) stamped with time_us (us)."""
        if time_us == self._stamp_us:  # e.g. the frame read after the answer to the last one: the same time
            stamp = self._stamp
        else:
            stamp = self._stamp = _pack_stamp(max(0, int(time_us)))
            self._stamp_us = time_us
        record = stamp + stamp.join(packets)  # every packet behind its stamp
        if self.flush_each:
            self._write(record)
            self.file.flush()
            return
        self._pending.append(record)
        self._pending_bytes += len(record)
        if self._pending_bytes >= PENDING_BYTES:
            self._write_pending()

    def _write_pending(self) -> None:
        """Hand the held records to the file, in one write (whole records)."""
        pending = self._pending
        if pending:
            self._write(b"".join(pending))
            pending.clear()
            self._pending_bytes = 0

    def flush(self) -> None:
        """Hand everything written so far to the operating system."""
        self._write_pending()
        self.file.flush()

    def close(self) -> None:
        """Close the file (what is held written first)."""
        self._write_pending()
        self.file.close()
