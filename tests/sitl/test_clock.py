"""Pacing of simulated time on the wall clock, and the lockstep gate."""

import pytest

from sitl.clock import LockstepGate, Pacer


def test_real_time_pacer_waits_until_the_wall_catches_up():
    pacer = Pacer(1.0)
    pacer.anchor(10.0, 0.0)
    assert pacer.wait(10.0, 0.001) == pytest.approx(0.001)
    assert pacer.wait(10.0004, 0.001) == pytest.approx(0.0006)
    assert pacer.wait(10.002, 0.001) == 0.0


def test_speed_factor_divides_the_wait_and_max_never_waits():
    fast = Pacer(4.0)
    fast.anchor(0.0, 0.0)
    assert fast.wait(0.0, 1.0) == pytest.approx(0.25)
    free = Pacer(None)
    free.anchor(0.0, 0.0)
    assert free.wait(0.0, 100.0) == 0.0


def test_pacer_re_anchors_instead_of_bursting_after_a_long_stall():
    pacer = Pacer(1.0, max_lag_s=0.1)
    pacer.anchor(0.0, 0.0)
    assert pacer.wait(5.0, 0.001) == 0.0  # 5 s behind: re-anchored at (5.0, 0.001)
    assert pacer.wait(5.0, 0.002) == pytest.approx(0.001)


def test_gate_accepts_only_the_echo_of_the_pending_frame():
    gate = LockstepGate(0.5)
    gate.sent(3000, wall_now=1.0)
    assert not gate.answer(2000)
    assert gate.pending_us == 3000
    assert gate.answer(3000)
    assert gate.pending_us is None
    assert not gate.answer(3000)  # a duplicate answer does not release another step


def test_gate_matches_the_echo_to_the_millisecond():
    gate = LockstepGate(0.5)
    gate.sent(7500, wall_now=0.0)  # a 400 Hz frame: the autopilot only sees time_boot_ms = 7
    assert gate.answer(7000)


def test_gate_resends_after_its_wall_clock_timeout():
    gate = LockstepGate(0.5)
    gate.sent(0, wall_now=1.0)
    assert gate.time_to_resend(1.2) == pytest.approx(0.3)
    assert gate.time_to_resend(1.6) == 0.0
    gate.resent(1.6)
    assert gate.resends == 1
    assert gate.time_to_resend(1.7) == pytest.approx(0.4)
    assert gate.pending_us == 0
