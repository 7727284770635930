"""The tlog: capped by QSP_TLOG_MAX_MB (rotation, one old file kept) and readable to its end after SIGKILL."""

from __future__ import annotations

import signal

from harness import Autopilot, FakeSim, State
from pymavlink import mavutil

from autopilot.tlog_file import RotatingFile
from qspse.stack import free_instance


def records(path) -> tuple[int, int]:
    """(whole records, bytes after the last whole one) of a .tlog: 8-byte stamp + one MAVLink 2 packet each."""
    data = path.read_bytes()
    k = n = 0
    while k + 8 + 10 <= len(data):
        head = data[k + 8 : k + 18]
        if head[0] != 0xFD:
            break
        size = 8 + 12 + head[1] + (13 if head[2] & 1 else 0)
        if k + size > len(data):
            break
        k, n = k + size, n + 1
    return n, len(data) - k


def read_to_the_end(path) -> int:
    """Messages pymavlink reads from the file, to its end."""
    log = mavutil.mavlink_connection(str(path), dialect="common")
    n = 0
    while log.recv_match() is not None:
        n += 1
    return n


def test_rotating_file_keeps_whole_writes_and_one_old_file(tmp_path):
    f = RotatingFile(tmp_path / "a.tlog", max_bytes=100)
    for k in range(25):
        f.write(bytes([k]) * 30)
    f.close()
    assert f.rotations == 6 and (tmp_path / "a.tlog.1").stat().st_size == 120  # four whole writes of 30
    assert (tmp_path / "a.tlog").stat().st_size == 30 and not (tmp_path / "a.tlog.2").exists()


def test_the_tlog_is_capped_and_readable_to_its_last_whole_message_after_sigkill(tmp_path):
    i = free_instance()
    sim = FakeSim(i)
    ap = Autopilot(tmp_path, i, "--param", "QSP_TLOG_MAX_MB=0.05")  # 50 kB
    try:
        sim.wait_autopilot()
        sim.run(State(), 1.5)  # about 100 kB of frames, answers and telemetry
        ap.proc.send_signal(signal.SIGKILL)
        ap.proc.wait(10)
    finally:
        ap.close()
        sim.close()
    current, old = tmp_path / "ap.tlog", tmp_path / "ap.tlog.1"
    assert old.exists() and not (tmp_path / "ap.tlog.2").exists()
    assert old.stat().st_size <= 50_000 + 4096  # the cap, plus at most one write's records
    assert current.stat().st_size <= 50_000 + 4096
    for path in (old, current):  # the current file may be empty: rotated within the last flush period
        whole, tail = records(path)
        assert tail == 0, (path, whole, tail)  # ends on a whole record
        assert read_to_the_end(path) == whole  # pymavlink reads every record, to the end
    assert records(old)[0] > 100
