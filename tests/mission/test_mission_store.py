"""The mission kept across restarts: saved whole, reloaded only if every item still passes the upload checks."""

import json

from pymavlink.dialects.v20 import common as mav

from autopilot.mission import DEFAULT_HOME, Fence, MissionItem
from autopilot.mission.store import load_mission, save_mission

NO_FENCE = Fence(0.0, 0.0)
REL = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


def _items():
    return (
        MissionItem(0, REL, mav.MAV_CMD_NAV_TAKEOFF, z=2.0, x=DEFAULT_HOME.lat_deg, y=DEFAULT_HOME.lon_deg),
        MissionItem(1, mav.MAV_FRAME_LOCAL_NED, mav.MAV_CMD_NAV_WAYPOINT, x=3.0, y=4.0, z=-2.0),
        MissionItem(2, mav.MAV_FRAME_MISSION, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH),
    )


def test_saved_mission_loads_back_equal_and_a_cleared_one_stays_cleared(tmp_path):
    path = tmp_path / "m" / "mission.json"
    assert load_mission(path, DEFAULT_HOME, NO_FENCE) == ([], None)  # nothing saved yet
    save_mission(path, _items())
    assert load_mission(path, DEFAULT_HOME, NO_FENCE) == (list(_items()), None)
    save_mission(path, ())
    assert load_mission(path, DEFAULT_HOME, NO_FENCE) == ([], None)


def test_an_item_the_fence_now_refuses_drops_the_mission_and_says_why(tmp_path):
    path = tmp_path / "mission.json"
    save_mission(path, _items())
    items, why = load_mission(path, DEFAULT_HOME, Fence(2.0, 0.0))  # the waypoint is 5 m out
    assert items == [] and "item 1 refused" in why


def test_a_corrupt_file_is_moved_aside(tmp_path):
    path = tmp_path / "mission.json"
    path.write_text("{not json")
    items, why = load_mission(path, DEFAULT_HOME, NO_FENCE)
    assert items == [] and "unreadable" in why
    assert not path.exists() and (tmp_path / "mission.json.corrupt").exists()
    path.write_text(json.dumps({"items": [{"seq": 0}]}))  # well-formed JSON, not an item
    items, why = load_mission(path, DEFAULT_HOME, NO_FENCE)
    assert items == [] and "bad item" in why
    save_mission(path, _items())
    edited = json.loads(path.read_text())
    edited["items"][1]["x"] = "three"  # a hand-edited value that is not a number
    path.write_text(json.dumps(edited))
    items, why = load_mission(path, DEFAULT_HOME, NO_FENCE)
    assert items == [] and "bad item" in why
