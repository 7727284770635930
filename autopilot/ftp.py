"""MAVLink FTP (FILE_TRANSFER_PROTOCOL) for a vehicle with no files: every request answered at once.

Ground stations try MAVFTP before the plain protocols (MAVProxy asks for `@PARAM/param.pck`
and waits for its FTP timeouts before falling back to PARAM_REQUEST_LIST). This server answers
as a file system with nothing in it: TerminateSession and ResetSessions are ACKed; opening,
reading, listing, CRC and removing say FileNotFound; creating and writing say Fail (read-only).
"""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as M

OP_TERMINATE, OP_RESET, OP_ACK, OP_NAK = 1, 2, 128, 129
ERR_FAIL, ERR_UNKNOWN_COMMAND, ERR_FILE_NOT_FOUND = 1, 7, 10
_NOT_FOUND = frozenset({3, 4, 5, 8, 10, 14, 15})  #: list, open RO, read, remove, rmdir, CRC32, burst read
_READ_ONLY = frozenset({6, 7, 9, 11, 12, 13})  #: create, write, mkdir, open WO, truncate, rename
_HEADER = struct.Struct("<HBBBBBBI")  #: seq, session, opcode, size, req_opcode, burst_complete, padding, offset


def ftp_reply(payload: bytes) -> bytes:
    """The 251-byte reply payload to one request payload: ACK, or NAK with the fitting error code."""
    seq, session, opcode, *_ = _HEADER.unpack_from(bytes(payload).ljust(_HEADER.size, b"\0"))
    if opcode in (OP_TERMINATE, OP_RESET):
        head, data = _HEADER.pack((seq + 1) & 0xFFFF, session, OP_ACK, 0, opcode, 0, 0, 0), b""
    else:
        err = ERR_FILE_NOT_FOUND if opcode in _NOT_FOUND else ERR_FAIL if opcode in _READ_ONLY else ERR_UNKNOWN_COMMAND
        head, data = _HEADER.pack((seq + 1) & 0xFFFF, session, OP_NAK, 1, opcode, 0, 0, 0), bytes([err])
    return (head + data).ljust(251, b"\0")


class FtpHandler:
    """Router handler: FILE_TRANSFER_PROTOCOL for this system -> the reply to its sender."""

    msg_types: tuple[str, ...] = ("FILE_TRANSFER_PROTOCOL",)

    def __init__(self, sysid: int) -> None:
        self.sysid = sysid

    def handle(self, msg, now: float) -> list:
        """One reply per request addressed to us (or to every system)."""
        if msg.target_system not in (0, self.sysid):
            return []
        reply = ftp_reply(bytes(msg.payload))
        return [M.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(), list(reply))]
