"""Logs survive: the GCS records a tlog, and a killed autopilot leaves one that pymavlink reads to its end."""

import os
import signal
import time

from pymavlink import mavutil


def _records(path) -> tuple[list, int]:
    """Messages pymavlink reads from a tlog, and the bytes they account for (8-byte stamp + packet each)."""
    log = mavutil.mavlink_connection(str(path))
    msgs, used = [], 0
    while (msg := log.recv_match()) is not None:
        msgs.append(msg)
        used += 8 + len(msg.get_msgbuf())
    return msgs, used


def test_gcs_log_records_a_readable_tlog(make_stack, tmp_path):
    stack = make_stack()
    obs = stack.observer()
    path = tmp_path / "gcs.tlog"
    code, out = stack.gcs(obs, "log", str(path), "--duration", "3")
    assert code == 0 and "logged" in out, out
    msgs, used = _records(path)
    kinds = {m.get_type() for m in msgs}
    assert {"HEARTBEAT", "ATTITUDE", "LOCAL_POSITION_NED", "NAMED_VALUE_FLOAT"} <= kinds, kinds
    assert used == path.stat().st_size  # every byte is a whole record
    stamps = [m._timestamp for m in msgs]
    assert stamps == sorted(stamps) and abs(stamps[-1] - time.time()) < 60  # wall-clock stamps


def test_a_killed_autopilot_leaves_a_tlog_read_to_its_last_message(make_stack):
    stack = make_stack()
    obs = stack.observer()
    # 3 s of simulated time: 3000 simulator frames (1 kHz) and the telemetry logged, however slow the machine
    assert obs.wait_until(lambda t: t.time_boot > 3.0, 60.0)
    os.kill(stack.procs["autopilot"].pid, signal.SIGKILL)
    stack.procs["autopilot"].wait(timeout=60)
    msgs, used = _records(stack.tlog)
    assert len(msgs) > 1000
    assert used == stack.tlog.stat().st_size  # nothing lost or cut: the last message is whole
