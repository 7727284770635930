"""Our GCS flies the same square mission from each file format over the real processes.

The three files in docs/examples describe one mission: take off to 3 m, corners at local NED
(3, 0), (3, 3), (0, 3) 3 m up with a 0.5 m acceptance radius, land. The WPL file carries
MAVProxy's home line as item 0, which is stored and not flown.
"""

import math
from pathlib import Path

import pytest

from tests.integration.stack import ModeRecorder

EXAMPLES = Path(__file__).parents[2] / "docs" / "examples"
CORNERS_ENU = [(0.0, 3.0, 3.0), (3.0, 3.0, 3.0), (3.0, 0.0, 3.0)]  # (east, north, up) of each corner, m
RADIUS = 0.5  # m, the files' acceptance radius


@pytest.mark.parametrize("name, first_corner_seq", [("square.toml", 1), ("square.plan", 1), ("square.waypoints", 2)])
def test_gcs_flies_each_mission_format_through_every_waypoint(make_stack, name, first_corner_seq):
    stack = make_stack()
    obs = stack.observer()
    seen = ModeRecorder(obs)
    code, out = stack.gcs(obs, "mission", "run", str(EXAMPLES / name), "--wait", "--wait-timeout", "150")
    assert code == 0 and "mission: done" in out, out
    assert "AUTO.MISSION" in seen.modes
    rows = stack.truth_rows()
    for corner in CORNERS_ENU:
        closest = min(math.dist((r["x"], r["y"], r["z"]), corner) for r in rows)
        assert closest < RADIUS, (name, corner, closest)
    corner_seqs = [first_corner_seq + i for i in range(3)]
    assert [s for s in seen.reached if s in corner_seqs] == corner_seqs  # reached, in order
    if name == "square.waypoints":
        assert 0 not in seen.reached  # the home line is not flown
    assert rows[-1]["armed"] == 0.0 and abs(rows[-1]["z"] - 0.15) < 0.05  # landed and disarmed
    assert max(r["load_z"] for r in rows) > 1.0  # the load was lifted
