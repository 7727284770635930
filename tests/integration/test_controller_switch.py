"""Switching the control law by parameter in a hover keeps the vehicle up, with the load on."""

import time

from tests.integration.stack import ModeRecorder

SWITCHES = ("1", "2", "3", "0")  # QSP_CTRL: pid-lqr, energy, lsmc, back to nftsmc
NAMES = {"0": "nftsmc", "1": "pid-lqr", "2": "energy", "3": "lsmc"}


def test_switching_controller_mid_hover_keeps_the_vehicle_up(make_stack):
    stack = make_stack()
    obs = stack.observer()
    seen = ModeRecorder(obs)
    code, out = stack.gcs(obs, "takeoff", "2", "--wait")
    assert code == 0, out
    hover_from = obs.telemetry.time_boot
    for value in SWITCHES:
        code, out = stack.gcs(obs, "param", "set", "QSP_CTRL", value)
        assert code == 0, out
        end = time.monotonic() + 600.0  # wall: a generous bound, the loop ends on vehicle time
        t0 = obs.telemetry.time_boot
        while obs.telemetry.time_boot < t0 + 6.0 and time.monotonic() < end:  # 6 s of vehicle time each
            obs.read(0.05)
        assert f"Flying with {NAMES[value]}" in seen.texts, seen.texts
    rows = [r for r in stack.truth_rows() if r["t"] >= hover_from + 1.0]
    assert rows and all(r["armed"] == 1.0 for r in rows)
    assert max(abs(r["z"] - 2.0) for r in rows) < 0.5  # up, within half a metre of the hover height
    assert max(abs(r["x"]) + abs(r["y"]) for r in rows) < 0.3
    assert min(r["load_z"] for r in rows) > 0.5  # the load stays lifted
    assert seen.modes[-1] == "AUTO.LOITER"
