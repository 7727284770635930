"""Missions flown again and again on the same two processes: every one flies, memory and descriptors stay flat."""

from __future__ import annotations

from tests.hardening.soak import fly_missions
from tests.integration.stack import Stack

ROUNDS = 6  #: the suite's soak; bench/soak_missions.py flies 50
RSS_GROWTH_MIB = 8.0  #: allowed growth of resident memory from round 2 to the last (allocator noise)


def test_missions_in_a_row_all_fly_and_leave_no_growth(tmp_path):
    # zenoh off: its embedded bus peers with every other zenoh process on the machine (other tests, other
    # stacks), whose connections come and go, so the simulator's descriptor count would be theirs, not ours
    off = ("--zenoh", "off")
    stack = Stack(tmp_path, sim_args=off, ap_args=off).start()
    try:
        record = fly_missions(stack, tmp_path, ROUNDS)
        rows = stack.truth_rows()
    finally:
        stack.stop()
    assert all(record.flown), [out[-300:] for ok, out in zip(record.flown, record.outputs) if not ok]
    for name in ("sitl", "autopilot"):
        rss, fds = record.rss_mib[name], record.fds[name]
        assert rss[-1] - rss[1] < RSS_GROWTH_MIB, (name, rss)
        assert fds[-1] <= fds[1], (name, fds)
    assert rows[-1]["armed"] == 0.0 and abs(rows[-1]["z"] - 0.15) < 0.05  # landed and disarmed at the end
