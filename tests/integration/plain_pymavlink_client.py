"""A ground station that knows nothing of qspse: pymavlink and the standard MAVLink / PX4 commands only.

Usage: python plain_pymavlink_client.py UDP_PORT NORTH EAST   (takes off to 2 m, goes there, lands)
Prints one line per step and a final 'OK'; exits 1 on any failure.
"""

import math
import os
import sys
import time

from pymavlink import mavutil

os.environ["MAVLINK20"] = "1"
mavutil.set_dialect("common")  # MAVLink 2 (mavutil read $MAVLINK20 at its import: choose again)

EARTH_RADIUS = 6378137.0
port, north, east = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
link = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=245, source_component=190)
mav = mavutil.mavlink
state = {"hb": 0.0, "pos": None, "armed": False, "home": None, "sys": None}


def pump(seconds):
    """Read for a while; keep our heartbeat going."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if time.monotonic() - state["hb"] > 1.0:
            link.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            state["hb"] = time.monotonic()
        msg = link.recv_match(blocking=True, timeout=0.05)
        if msg is None:
            continue
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.autopilot != mav.MAV_AUTOPILOT_INVALID:
            state["sys"] = msg.get_srcSystem()
            state["armed"] = bool(msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
        elif kind == "LOCAL_POSITION_NED":
            state["pos"] = (msg.x, msg.y, msg.z)
        elif kind == "HOME_POSITION":
            state["home"] = (msg.latitude * 1e-7, msg.longitude * 1e-7, msg.altitude * 1e-3)
        elif kind == "COMMAND_ACK":
            state.setdefault("acks", []).append((msg.command, msg.result))


def until(what, condition, timeout=90.0):
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            print(f"FAILED waiting for {what}: {state}")
            sys.exit(1)
        pump(0.05)
    print(what, flush=True)


def command(cmd, *params):
    """COMMAND_LONG until ACCEPTED: re-sent (confirmation + 1) without an ACK, retried after TEMPORARILY_REJECTED."""
    p = list(params) + [0.0] * (7 - len(params))
    for attempt in range(10):
        state["acks"] = []
        link.mav.command_long_send(state["sys"], 1, cmd, attempt, *p)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            pump(0.05)
            results = [result for c, result in state["acks"] if c == cmd]
            if results and results[0] == mav.MAV_RESULT_ACCEPTED:
                return
            if results and results[0] != mav.MAV_RESULT_TEMPORARILY_REJECTED:
                print(f"FAILED: command {cmd} result {results[0]}")
                sys.exit(1)
            if results:
                pump(1.0)
                break
    print(f"FAILED: command {cmd} not accepted")
    sys.exit(1)


until("heartbeat", lambda: state["sys"] is not None, 30.0)
link.mav.command_long_send(
    state["sys"], 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0
)
until("home", lambda: state["home"] is not None and state["pos"] is not None, 30.0)
lat0, lon0, alt0 = state["home"]
command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
until("armed", lambda: state["armed"])
home_down = state["pos"][2]  # on the ground: read before the takeoff, which a fast stack flies at once
command(mav.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 0.0, math.nan, math.nan, math.nan, alt0 + 2.0)
until("at 2 m", lambda: abs(state["pos"][2] - (home_down - 2.0)) < 0.15)
lat = lat0 + math.degrees(north / EARTH_RADIUS)
lon = lon0 + math.degrees(east / (EARTH_RADIUS * math.cos(math.radians(lat0))))
link.mav.command_int_send(
    state["sys"],
    1,
    mav.MAV_FRAME_GLOBAL_INT,
    mav.MAV_CMD_DO_REPOSITION,
    0,
    0,
    -1.0,
    mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE,
    0.0,
    math.nan,
    int(round(lat * 1e7)),
    int(round(lon * 1e7)),
    alt0 + 2.0,
)
until("at the point", lambda: math.hypot(state["pos"][0] - north, state["pos"][1] - east) < 0.2)
command(mav.MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0, math.nan, math.nan, math.nan, math.nan)
until("landed and disarmed", lambda: not state["armed"], 120.0)
print("OK", flush=True)
