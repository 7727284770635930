"""STATUSTEXT messages for any length of text (MAVLink 2 chunking: id, chunk_seq).

API: ``statustext(severity, text) -> list[MAVLink_statustext_message]``; one message when
the text fits in 50 bytes (id 0), else 50-byte chunks sharing a fresh id (1..65535, in
turn), the last one shorter than 50 (an empty one if needed). MAVProxy joins such chunks.
"""

from __future__ import annotations

from itertools import cycle

from pymavlink.dialects.v20 import common as mav

TEXT_LEN = 50
_chunk_ids = cycle(range(1, 65536))


def statustext(severity: int, text: str) -> list[mav.MAVLink_statustext_message]:
    """STATUSTEXT message(s) carrying text at MAV_SEVERITY severity."""
    data = text.encode("utf-8", "replace")
    if len(data) <= TEXT_LEN:
        return [mav.MAVLink_statustext_message(severity, data)]
    chunks = [data[i : i + TEXT_LEN] for i in range(0, len(data), TEXT_LEN)]
    if len(chunks[-1]) == TEXT_LEN:
        chunks.append(b"")
    chunk_id = next(_chunk_ids)
    return [mav.MAVLink_statustext_message(severity, c, chunk_id, n) for n, c in enumerate(chunks)]
