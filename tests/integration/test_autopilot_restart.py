"""Lockstep survives a restarted autopilot: the simulator waits, re-sends its frame, and resumes with the new one."""
import time


def _sim_time(stack, seconds: float) -> float:
    """Latest simulated time in the truth log after letting it run seconds of wall time."""
    time.sleep(seconds)
    rows = stack.truth_rows()
    return rows[-1]["t"] if rows else 0.0


def test_simulator_pauses_without_autopilot_and_resumes_with_a_new_one(make_stack):
    stack = make_stack(sim_args=("--speed", "max", "--truth-rate", "10"))
    running = _sim_time(stack, 3.0)
    assert running > 1.0  # lockstep with the first autopilot
    first = stack.procs[1]
    first.terminate()
    first.wait(timeout=10)
    stalled = _sim_time(stack, 0.5)
    assert _sim_time(stack, 1.5) == stalled  # no autopilot, no time
    stack.spawn("autopilot2", "-m", "autopilot", "--instance", str(stack.i))
    resumed = _sim_time(stack, 4.0)
    assert resumed > stalled + 1.0
    assert "frame sent again" in stack.log("sitl")
