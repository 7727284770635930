"""The GCS CLI's parameter and mission subcommands, and its answers to bad requests, over real processes."""

import math

from tests.integration.stack import SHORT_MISSION as MISSION
from tests.integration.stack import ModeRecorder


def test_param_set_get_mission_round_trip_and_run(make_stack, tmp_path):
    stack = make_stack()
    obs = stack.observer()
    seen = ModeRecorder(obs)

    code, out = stack.gcs(obs, "param", "set", "MIS_TAKEOFF_ALT", "2.5")
    assert code == 0 and out.strip().splitlines()[-1] == "2.5", out
    code, out = stack.gcs(obs, "param", "get", "MIS_TAKEOFF_ALT")
    assert code == 0 and out.strip().splitlines()[-1] == "2.5", out
    code, out = stack.gcs(obs, "param", "list", "--filter", "MIS_TAKEOFF")
    assert code == 0 and "MIS_TAKEOFF_ALT" in out and "2.5" in out, out

    plan = tmp_path / "m.toml"
    plan.write_text(MISSION)
    code, out = stack.gcs(obs, "mission", "upload", str(plan))
    assert code == 0 and "uploaded 3 items" in out, out
    back = tmp_path / "back.waypoints"
    code, out = stack.gcs(obs, "mission", "download", str(back))
    assert code == 0 and len(back.read_text().strip().splitlines()) >= 4, out  # header + 3 items

    code, out = stack.gcs(obs, "mission", "run", "--wait", "--wait-timeout", "120")
    assert code == 0 and "mission: done" in out, out
    assert "AUTO.MISSION" in seen.modes
    rows = stack.truth_rows()
    # world ENU: north 1.5 = y, east -1.0 = x, alt 2.5 about home; within the default acceptance radius
    assert min(math.dist((r["x"], r["y"], r["z"]), (-1.0, 1.5, 2.5)) for r in rows) < 0.5
    assert rows[-1]["armed"] == 0.0 and abs(rows[-1]["z"] - 0.15) < 0.05


def test_bad_requests_get_a_clear_answer_and_a_failing_exit_code(make_stack):
    stack = make_stack()
    obs = stack.observer()
    code, out = stack.gcs(obs, "mode", "SPORT")
    assert code == 1 and "unknown mode 'SPORT'" in out, out
    code, out = stack.gcs(obs, "param", "get", "NO_SUCH_PARAM")
    assert code == 1 and "error" in out, out
    code, out = stack.gcs(obs, "mission", "upload", "/nonexistent/m.toml")
    assert code == 1 and "error" in out, out
    code, out = stack.gcs(obs, "goto", "1", "1", "-2")  # disarmed, on the ground
    assert code == 1 and "DO_REPOSITION" in out, out
