"""STATUSTEXT messages for any length of text (MAVLink 2 chunking: id, chunk_seq).

API: ``statustext(severity, text, chunk_id=1) -> list[MAVLink_statustext_message]``;
one message when the text fits in 50 characters (id 0), else 50-character chunks sharing
``chunk_id`` (1..65535), the last one shorter than 50 (an empty one if needed).
"""
from __future__ import annotations

from pymavlink.dialects.v20 import common as mav

TEXT_LEN = 50


def statustext(severity: int, text: str, chunk_id: int = 1) -> list[mav.MAVLink_statustext_message]:
    """STATUSTEXT message(s) carrying text at MAV_SEVERITY severity."""
    data = text.encode("utf-8", "replace")
    if len(data) <= TEXT_LEN:
        return [mav.MAVLink_statustext_message(severity, data)]
    chunks = [data[i:i + TEXT_LEN] for i in range(0, len(data), TEXT_LEN)]
    if len(chunks[-1]) == TEXT_LEN:
        chunks.append(b"")
    return [mav.MAVLink_statustext_message(severity, c, chunk_id, n) for n, c in enumerate(chunks)]
