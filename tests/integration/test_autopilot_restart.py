"""Lockstep survives a restarted autopilot: the simulator waits, re-sends its frame, and resumes with the new one."""

import time


def _sim_time(stack) -> float:
    """Latest simulated time in the truth log, s."""
    rows = stack.truth_rows()
    return rows[-1]["t"] if rows else 0.0


def _settled(stack, quiet: float = 1.0, wall_limit: float = 120.0) -> float:
    """Wait until the simulator's time has not moved for quiet wall s (its last rows flushed); returns it."""
    end = time.monotonic() + wall_limit
    last, since = _sim_time(stack), time.monotonic()
    while time.monotonic() - since < quiet:
        assert time.monotonic() < end, f"simulated time still running at {last:.3f} s without an autopilot"
        time.sleep(0.1)
        if (now := _sim_time(stack)) != last:
            last, since = now, time.monotonic()
    return last


def _until_past(stack, t: float, wall_limit: float = 120.0) -> float:
    """Wait until the simulator's time passes t (s); returns it (fails after wall_limit s)."""
    end = time.monotonic() + wall_limit
    while (now := _sim_time(stack)) <= t:
        assert time.monotonic() < end, f"simulated time stuck at {now:.3f} s"
        time.sleep(0.2)
    return now


def test_simulator_pauses_without_autopilot_and_resumes_with_a_new_one(make_stack):
    stack = make_stack(sim_args=("--truth-rate", "10"))
    _until_past(stack, 1.0)  # lockstep with the first autopilot
    first = stack.procs["autopilot"]
    first.terminate()
    first.wait(timeout=60)
    stalled = _settled(stack)  # no autopilot, no time: the truth log stops growing (else this fails)
    time.sleep(1.5)
    assert _sim_time(stack) == stalled
    stack.spawn("autopilot2", "-m", "autopilot", "--instance", str(stack.i))
    _until_past(stack, stalled + 1.0)  # the new autopilot answers the re-sent frame and time goes on
    assert "frame sent again" in stack.log("sitl")
