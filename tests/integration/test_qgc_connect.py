"""QGroundControl's connect sequence replayed against the real processes (QGC itself can't run here):
every answer it waits for arrives, and none of its warning conditions (firmware version, missing
parameters, setup incomplete) remains; then the flight ULog, served over the log protocol and MAVFTP,
read by pyulog's own tools, the MAVLink console, and a ULog surviving SIGKILL.

One stack for everything (the lockstep simulator at full speed); the ground station is this test, with
pymavlink, on the GCS link.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import struct
import subprocess
import sys
import time
import zlib
from collections import deque

from pymavlink.dialects.v20 import common as M

from autopilot.mavlink_extra import register

register(M.mavlink_map)  # PROTOCOL_VERSION, COMPONENT_METADATA, AVAILABLE_MODES ... decode too

#: what QGroundControl's PX4 plugin reads at connect (AirframeComponent, SensorsComponent, PowerComponent,
#: the flight-mode and radio setup prerequisites, the vehicle's id)
QGC_PARAMS = (
    "SYS_AUTOSTART",
    "COM_RC_IN_MODE",
    "CAL_GYRO0_ID",
    "CAL_ACC0_ID",
    "CAL_MAG0_ID",
    "SYS_HAS_MAG",
    "BAT1_SOURCE",
    "BAT1_V_CHARGED",
    "BAT1_V_EMPTY",
    "BAT1_N_CELLS",
    "MAV_SYS_ID",
    "COM_DISARM_LAND",
    "MPC_XY_VEL_MAX",
)
QGC_MIN_PX4 = (
    1,
    4,
    1,
)  #: below this QGroundControl shows "QGroundControl supports PX4 Pro firmware Version 1.4.1 and above"


class _Udp:
    """UDP to the autopilot's GCS port, as a file pymavlink writes packets to."""

    def __init__(self, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)  # a busy test reads late
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.dst = ("127.0.0.1", port)

    def write(self, data: bytes) -> None:
        self.sock.sendto(data, self.dst)


class _Link:
    """pymavlink's MAVLink 2 codec on a UDP socket (system 255, component 190)."""

    def __init__(self, port: int) -> None:
        self.udp = _Udp(port)
        self.mav = M.MAVLink(self.udp, 255, 190)
        self.mav.robust_parsing = True
        self.queue: deque = deque()

    def recv(self):
        if not self.queue:
            try:
                data, _ = self.udp.sock.recvfrom(65535)
            except TimeoutError:
                return None
            self.queue.extend(self.mav.parse_buffer(data) or [])
        return self.queue.popleft() if self.queue else None


class Gcs:
    """A pymavlink ground station with the few helpers the sequence needs."""

    def __init__(self, port: int, stack) -> None:
        self.link = _Link(port)
        self.stack, self.sys, self._hb = stack, 0, 0.0

    def recv(self):
        if time.monotonic() - self._hb > 1.0:
            self._hb = time.monotonic()
            self.link.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        msg = self.link.recv()
        if msg is not None and msg.get_type() == "HEARTBEAT" and msg.autopilot == M.MAV_AUTOPILOT_PX4:
            self.sys = msg.get_srcSystem()
        return msg

    def wait(self, what, predicate, timeout: float = 30.0):
        """The first message satisfying predicate (wall timeout, a safety net)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            msg = self.recv()
            if msg is not None and predicate(msg):
                return msg
            self.stack.check()
        raise AssertionError(f"no {what} within {timeout} s")

    def command(self, command: int, *params: float, reply=None):
        """COMMAND_LONG; (its COMMAND_ACK, the first message of type `reply` or None)."""
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        self.link.mav.command_long_send(self.sys, 1, command, 0, *p)
        got_ack = got_reply = None
        end = time.monotonic() + 20.0
        while time.monotonic() < end and (got_ack is None or (reply and got_reply is None)):
            msg = self.recv()
            if msg is None:
                continue
            if msg.get_type() == "COMMAND_ACK" and msg.command == command:
                got_ack = msg
            elif reply and msg.get_type() == reply:
                got_reply = msg
            if got_ack is not None and got_ack.result != M.MAV_RESULT_ACCEPTED:
                break
        assert got_ack is not None, f"no COMMAND_ACK for {command}"
        return got_ack, got_reply

    def ftp(self, seq: int, opcode: int, session: int = 0, offset: int = 0, data: bytes = b"", size: int | None = None):
        """One MAVFTP request; the replies until one answers it (a burst: until burst_complete, or what came
        before a pause); re-sent after 2 s without an answer, as ground stations do."""
        head = struct.pack("<HBBBBBBI", seq, session, opcode, len(data) if size is None else size, 0, 0, 0, offset)
        out: list = []
        for _attempt in range(10):
            self.link.mav.file_transfer_protocol_send(0, self.sys, 1, list((head + data).ljust(251, b"\0")))
            end = time.monotonic() + 2.0
            while time.monotonic() < end:
                msg = self.recv()
                self.stack.check()
                if msg is None or msg.get_type() != "FILE_TRANSFER_PROTOCOL":
                    continue
                raw = bytes(msg.payload)
                _seq, _sess, op, n, req, burst, _pad, ofs = struct.unpack_from("<HBBBBBBI", raw)
                if req != opcode or (opcode == 15 and ofs != offset + sum(len(c) for _, c, _ in out)):
                    continue
                out.append((op, raw[12 : 12 + n], ofs))
                if opcode != 15 or op != 128 or burst:
                    return out
            if out:
                return out
        raise AssertionError(f"no MAVFTP answer to opcode {opcode}")

    def download(self, path: str) -> bytes:
        """A whole file over MAVFTP (open, burst reads, terminate)."""
        [(op, data, _)] = self.ftp(1, 4, data=path.encode())
        assert op == 128, f"MAVFTP open {path}: NAK {data!r}"
        size = struct.unpack("<I", data[:4])[0]
        blob, seq = b"", 2
        while len(blob) < size:
            for op, chunk, ofs in self.ftp(seq, 15, offset=len(blob)):
                assert op == 128 and ofs == len(blob)
                blob += chunk
            seq = (seq + 40) & 0xFFFF  # a uint16 that wraps, as every ground station's
        self.ftp(seq, 1)
        return blob


def qgc_param_hash(values: dict[str, tuple[float, int]]) -> int:
    """QGroundControl's cache check: CRC-32 (no inversions) over name and 4 value bytes, names in order."""
    crc = 0

    def part(data: bytes, crc: int) -> int:
        for b in data:
            crc ^= b
            for _ in range(8):
                crc = (crc >> 1) ^ (0xEDB88320 if crc & 1 else 0)
        return crc

    for name in sorted(values):
        wire, _type = values[name]
        crc = part(struct.pack("<f", wire), part(name.encode(), crc))
    return crc


def fetch_params(gcs: Gcs) -> tuple[dict[str, tuple[float, int]], object]:
    """PARAM_REQUEST_LIST as QGC sends it, missing indices re-read after a pause as QGC does:
    (name -> (wire float, type), the _HASH_CHECK PARAM_VALUE)."""
    gcs.link.mav.param_request_list_send(gcs.sys, 1)
    values: dict[str, tuple[float, int]] = {}
    indices: set[int] = set()
    hash_msg, count, end, last = None, None, time.monotonic() + 60.0, time.monotonic()
    while (count is None or len(indices) < count) and time.monotonic() < end:
        msg = gcs.recv()
        if msg is not None and msg.get_type() == "PARAM_VALUE":
            last = time.monotonic()
            if msg.param_id == "_HASH_CHECK":
                hash_msg = msg
                continue
            values[msg.param_id] = (msg.param_value, msg.param_type)
            indices.add(msg.param_index)
            count = msg.param_count
        elif count is not None and time.monotonic() - last > 1.0:
            for i in [i for i in range(count) if i not in indices][:10]:
                gcs.link.mav.param_request_read_send(gcs.sys, 1, b"", i)
            last = time.monotonic()
    assert count is not None and len(values) == count, f"{len(values)} of {count} parameters"
    return values, hash_msg


def download_log(gcs: Gcs, size: int) -> dict[int, bytes]:
    """Log 1 by LOG_REQUEST_DATA, as ground stations fetch it: the whole, then each missing range again when the
    stream pauses (a datagram lost in a busy receiver's socket buffer); {offset: data}."""
    got: dict[int, bytes] = {}
    gcs.link.mav.log_request_data_send(gcs.sys, 1, 1, 0, 0xFFFFFFFF)
    end, last = time.monotonic() + 60.0, time.monotonic()
    while sum(map(len, got.values())) < size and time.monotonic() < end:
        msg = gcs.recv()
        if msg is not None and msg.get_type() == "LOG_DATA" and msg.count:
            got[msg.ofs] = bytes(msg.data[: msg.count])
            last = time.monotonic()
        elif time.monotonic() - last > 1.0:  # paused: ask for the first gap
            ofs = next(k for k in range(0, size, 90) if k not in got)
            stop = next((k for k in range(ofs, size, 90) if k in got), size)
            gcs.link.mav.log_request_data_send(gcs.sys, 1, 1, ofs, stop - ofs)
            last = time.monotonic()
    return got


def test_qgc_connect_sequence_then_flight_ulog_over_log_protocol_and_mavftp(make_stack):
    stack = make_stack()
    gcs = Gcs(stack.ports.gcs, stack)
    gcs.wait("autopilot heartbeat", lambda m: gcs.sys != 0, timeout=120)

    # 1. AUTOPILOT_VERSION: capabilities and a PX4 version QGC accepts
    ack, ver = gcs.command(M.MAV_CMD_REQUEST_MESSAGE, 148, reply="AUTOPILOT_VERSION")
    assert ack.result == M.MAV_RESULT_ACCEPTED and ver is not None
    v = ver.flight_sw_version
    assert ((v >> 24) & 0xFF, (v >> 16) & 0xFF, (v >> 8) & 0xFF) >= QGC_MIN_PX4 and v & 0xFF == 255
    assert ver.capabilities & M.MAV_PROTOCOL_CAPABILITY_MAVLINK2 and ver.capabilities & M.MAV_PROTOCOL_CAPABILITY_FTP
    # 2. PROTOCOL_VERSION, both ways QGC and MAVSDK ask
    for request in ((M.MAV_CMD_REQUEST_MESSAGE, 300), (M.MAV_CMD_REQUEST_PROTOCOL_VERSION, 1)):
        ack, pv = gcs.command(*request, reply="PROTOCOL_VERSION")
        assert ack.result == M.MAV_RESULT_ACCEPTED and pv.version == 200 and pv.min_version <= 200 <= pv.max_version
    # 3. COMPONENT_METADATA -> the general metadata over MAVFTP -> the parameter metadata
    ack, meta = gcs.command(M.MAV_CMD_REQUEST_MESSAGE, 397, reply="COMPONENT_METADATA")
    assert ack.result == M.MAV_RESULT_ACCEPTED and meta.uri.startswith(b"mftp://")
    general_raw = gcs.download(meta.uri.decode()[len("mftp://") :])
    assert zlib.crc32(general_raw) == meta.file_crc
    general = json.loads(general_raw)
    [param_type] = [t for t in general["metadataTypes"] if t["type"] == 1]
    param_raw = gcs.download(param_type["uri"][len("mftp://") :])
    assert zlib.crc32(param_raw) == param_type["fileCrc"]
    param_meta = {p["name"]: p for p in json.loads(param_raw)["parameters"]}
    # 4. AVAILABLE_MODES, one by one as QGC asks, and CURRENT_MODE
    ack, first = gcs.command(M.MAV_CMD_REQUEST_MESSAGE, 435, 1, reply="AVAILABLE_MODES")
    assert ack.result == M.MAV_RESULT_ACCEPTED
    names = {first.mode_index: first.mode_name}
    for i in range(2, first.number_modes + 1):
        _, mode = gcs.command(M.MAV_CMD_REQUEST_MESSAGE, 435, i, reply="AVAILABLE_MODES")
        names[mode.mode_index] = mode.mode_name
    assert {"Position", "Hold", "Mission", "Return", "Land", "Takeoff", "Offboard"} <= set(names.values())
    gcs.wait("CURRENT_MODE", lambda m: m.get_type() == "CURRENT_MODE")
    # 5. TIMESYNC answered with our ts1
    gcs.link.mav.timesync_send(0, 123456789)
    ts = gcs.wait("TIMESYNC answer", lambda m: m.get_type() == "TIMESYNC" and m.ts1 == 123456789)
    assert ts.tc1 > 0
    # 6. parameters: _HASH_CHECK first, every one QGC reads, its setup-complete conditions, its cache hash
    values, hash_msg = fetch_params(gcs)
    assert hash_msg is not None and hash_msg.param_type == M.MAV_PARAM_TYPE_UINT32
    assert struct.unpack("<I", struct.pack("<f", hash_msg.param_value))[0] == qgc_param_hash(values)
    missing = [n for n in QGC_PARAMS if n not in values]
    assert missing == []

    def ivalue(name: str) -> int:
        return struct.unpack("<i", struct.pack("<f", values[name][0]))[0]

    assert ivalue("SYS_AUTOSTART") != 0  # airframe set up
    assert ivalue("CAL_GYRO0_ID") and ivalue("CAL_ACC0_ID") and ivalue("CAL_MAG0_ID")  # sensors calibrated
    assert values["BAT1_V_CHARGED"][0] and values["BAT1_V_EMPTY"][0] and ivalue("BAT1_N_CELLS")  # power set up
    assert ivalue("COM_RC_IN_MODE") == 1 and ivalue("MAV_SYS_ID") == gcs.sys
    assert set(param_meta) == set(values)  # every parameter has its metadata
    assert param_meta["BAT1_V_CHARGED"]["units"] == "V" and param_meta["MAV_SYS_ID"]["shortDesc"]
    # the cached list: PARAM_SET _HASH_CHECK stops the stream at once
    gcs.link.mav.param_request_list_send(gcs.sys, 1)
    gcs.wait("hash", lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "_HASH_CHECK")
    gcs.link.mav.param_set_send(gcs.sys, 1, b"_HASH_CHECK", hash_msg.param_value, M.MAV_PARAM_TYPE_UINT32)
    after, end = 0, time.monotonic() + 1.0
    while time.monotonic() < end:
        msg = gcs.recv()
        after += msg is not None and msg.get_type() == "PARAM_VALUE"
    assert after < len(values) // 2
    # 7. the other streams QGC shows: GNSS, battery (SYS_STATUS and BATTERY_STATUS), VFR_HUD
    gps = gcs.wait("GPS_RAW_INT", lambda m: m.get_type() == "GPS_RAW_INT")
    assert gps.fix_type == 3 and gps.satellites_visible >= 6 and abs(gps.lat * 1e-7 - 47.397742) < 1e-4
    status = gcs.wait("SYS_STATUS", lambda m: m.get_type() == "SYS_STATUS")
    assert 14.0 < status.voltage_battery / 1000 < 16.8 and 90 <= status.battery_remaining <= 100
    bat = gcs.wait("BATTERY_STATUS", lambda m: m.get_type() == "BATTERY_STATUS")
    assert bat.battery_remaining >= 90 and bat.voltages[0] == status.voltage_battery
    gcs.wait("VFR_HUD", lambda m: m.get_type() == "VFR_HUD")
    for storage in (M.MAV_CMD_PREFLIGHT_STORAGE, M.MAV_CMD_RUN_PREARM_CHECKS):
        assert gcs.command(storage)[0].result == M.MAV_RESULT_ACCEPTED
    # QGC's MAVLink Console: a line typed into the shell, its answer and the prompt
    line = b"ver all\n"
    gcs.link.mav.serial_control_send(10, 3, 0, 0, len(line), list(line.ljust(70, b"\0")))
    text, end = b"", time.monotonic() + 20.0
    while not text.endswith(b"nsh> ") and time.monotonic() < end:
        msg = gcs.recv()
        if msg is not None and msg.get_type() == "SERIAL_CONTROL":
            text += bytes(msg.data[: msg.count])
    assert b"PX4 version: 1.15.0" in text

    # 8. a short flight on the ground (arm, run the rotors at idle, disarm) leaves a ULog
    assert gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0].result == M.MAV_RESULT_ACCEPTED
    end = time.monotonic() + 1.5
    while time.monotonic() < end:
        gcs.recv()
    assert gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0)[0].result == M.MAV_RESULT_ACCEPTED
    ulog = stack.folder / "autopilot-1.ulg"
    end = time.monotonic() + 10.0
    while time.monotonic() < end and not (ulog.exists() and ulog.stat().st_size > 10000):
        gcs.recv()
    time.sleep(1.0)  # closed at the next step, flushed
    # the log protocol lists it and serves it byte for byte
    gcs.link.mav.log_request_list_send(gcs.sys, 1, 0, 0xFFFF)
    entry = gcs.wait("LOG_ENTRY", lambda m: m.get_type() == "LOG_ENTRY")
    assert entry.num_logs == 1 and entry.id == 1 and 10000 < entry.size <= ulog.stat().st_size
    got = download_log(gcs, entry.size)
    downloaded = b"".join(got[k] for k in sorted(got))
    assert downloaded == ulog.read_bytes()[: entry.size]  # as listed (a log still being closed grows after)
    # MAVFTP lists it under /log and serves the same bytes
    [(op, listing, _)] = gcs.ftp(500, 3, data=b"/log")
    assert op == 128 and b"Fautopilot-1.ulg\t" in listing
    assert gcs.download("/log/autopilot-1.ulg")[: entry.size] == downloaded
    # pyulog's own tools read it: the topics, the parameters, the messages
    copy = stack.folder / "downloaded.ulg"
    copy.write_bytes(downloaded)
    info = subprocess.run(["ulog_info", str(copy)], capture_output=True, text=True, timeout=60)
    assert info.returncode == 0, info.stderr
    for topic in (
        "vehicle_local_position",
        "vehicle_attitude",
        "actuator_motors",
        "vehicle_thrust_setpoint",
        "payload_swing",
    ):
        assert topic in info.stdout
    from pyulog import ULog

    log = ULog(str(copy))
    pos = log.get_dataset("vehicle_local_position").data
    assert len(pos["timestamp"]) >= 20 and abs(float(pos["z"][-1]) + 0.15) < 0.05  # standing: NED z = -0.15 m
    assert log.initial_parameters["MAV_SYS_ID"] == gcs.sys
    assert any("Armed" in m.message for m in log.logged_messages)

    # 9. SIGKILL in flight: the file ends on a message boundary, readable to there
    assert gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0].result == M.MAV_RESULT_ACCEPTED
    second = stack.folder / "autopilot-2.ulg"
    end = time.monotonic() + 30.0
    while time.monotonic() < end and not (second.exists() and second.stat().st_size > 20000):
        gcs.recv()
    os.kill(stack.procs["autopilot"].pid, signal.SIGKILL)
    stack.procs["autopilot"].wait(timeout=10)
    killed = ULog(str(second))
    assert len(killed.get_dataset("vehicle_attitude").data["timestamp"]) >= 10
    run = subprocess.run([sys.executable, "-m", "pyulog.info", str(second)], capture_output=True, text=True)
    assert "vehicle_attitude" in run.stdout or run.returncode == 0
