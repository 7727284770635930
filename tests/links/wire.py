"""Raw MAVLink over UDP for the link tests: a socket that sends hand-made packets and reads what comes back."""

from __future__ import annotations

import os
import socket
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink

from common.link.signing import Signer


class RawPeer:
    """A UDP socket with its own MAVLink ids (and key): packs messages, sends raw bytes, collects replies."""

    def __init__(
        self, port: int, sysid: int = 255, compid: int = 190, key: bytes | None = None, link_id: int = 7
    ) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.to = ("127.0.0.1", port)
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.reader = mavlink.MAVLink(None)  # reads without a key: accepts signed and unsigned
        self.reader.robust_parsing = True
        if key is not None:
            Signer(self.mav, key, link_id)

    def packet(self, msg) -> bytes:
        """msg packed (signed when keyed), advancing seq."""
        buf = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) & 0xFF
        return bytes(buf)

    def send_raw(self, data: bytes) -> None:
        """Send bytes as one datagram to the autopilot."""
        self.sock.sendto(data, self.to)

    def send(self, msg) -> bytes:
        """Pack and send msg; its bytes."""
        data = self.packet(msg)
        self.send_raw(data)
        return data

    def read(self, duration: float) -> list:
        """The messages received within duration wall s."""
        out: list = []
        end = time.monotonic() + duration
        while time.monotonic() < end:
            try:
                data = self.sock.recv(65535)
            except (TimeoutError, BlockingIOError):
                continue
            except ConnectionRefusedError:
                continue
            out.extend(m for m in (self.reader.parse_buffer(data) or ()) if m.get_type() != "BAD_DATA")
        return out

    def hello(self, timeout: float = 60.0) -> list:
        """Send HEARTBEATs until the autopilot answers with its own (it may still be starting); what came."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.send(heartbeat())
            got = self.read(0.5)
            if any(m.get_type() == "HEARTBEAT" and m.autopilot != mavlink.MAV_AUTOPILOT_INVALID for m in got):
                return got
        raise TimeoutError("no autopilot heartbeat")

    def acks(self, command: int, duration: float) -> list:
        """COMMAND_ACKs for command received within duration wall s."""
        return [m for m in self.read(duration) if m.get_type() == "COMMAND_ACK" and m.command == command]

    def ack(self, command: int, budget: float = 10.0):
        """The first COMMAND_ACK for command within budget wall s, or None."""
        end = time.monotonic() + budget
        while time.monotonic() < end:
            got = self.acks(command, 0.2)
            if got:
                return got[0]
        return None

    def texts(self, budget: float = 10.0, wanted: str = "") -> list[str]:
        """STATUSTEXTs read until one contains wanted (or budget wall s pass)."""
        out: list[str] = []
        end = time.monotonic() + budget
        while time.monotonic() < end and not any(wanted in t for t in out):
            out.extend(m.text for m in self.read(0.2) if m.get_type() == "STATUSTEXT")
        return out

    def close(self) -> None:
        self.sock.close()


def heartbeat() -> mavlink.MAVLink_heartbeat_message:
    """A ground station's HEARTBEAT."""
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE, 3
    )


def arm(sysid: int, on: bool = True) -> mavlink.MAVLink_command_long_message:
    """COMPONENT_ARM_DISARM for system sysid, component 1."""
    return mavlink.MAVLink_command_long_message(
        sysid, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1.0 if on else 0.0, 0, 0, 0, 0, 0, 0
    )


def request_message(sysid: int, message_id: int, compid: int = 1) -> mavlink.MAVLink_command_long_message:
    """REQUEST_MESSAGE for system sysid, component compid."""
    return mavlink.MAVLink_command_long_message(
        sysid, compid, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, float(message_id), 0, 0, 0, 0, 0, 0
    )
