"""Telemetry folding: modes in PX4's encoding, armed flag, NED state, named values, foreign heartbeats."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.telemetry import Telemetry, mode_name

ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED | mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED


def _hb(custom_mode: int, base_mode: int = ARMED, autopilot: int = mavlink.MAV_AUTOPILOT_PX4):
    return mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_QUADROTOR, autopilot, base_mode, custom_mode, 4, 3)


@pytest.mark.parametrize(
    "main,sub,name",
    [
        (3, 0, "POSCTL"),
        (6, 0, "OFFBOARD"),
        (4, 2, "AUTO.TAKEOFF"),
        (4, 3, "AUTO.LOITER"),
        (4, 4, "AUTO.MISSION"),
        (4, 5, "AUTO.RTL"),
        (4, 6, "AUTO.LAND"),
    ],
)
def test_px4_custom_mode_names(main, sub, name):
    assert mode_name(main << 16 | sub << 24) == name


def test_heartbeat_sets_mode_and_armed_but_a_simulator_heartbeat_is_ignored():
    t = Telemetry()
    t.update(_hb(4 << 16 | 3 << 24))
    assert (t.mode, t.armed, t.heartbeats) == ("AUTO.LOITER", True, 1)
    t.update(_hb(0, base_mode=0, autopilot=mavlink.MAV_AUTOPILOT_INVALID))
    assert (t.mode, t.armed, t.heartbeats) == ("AUTO.LOITER", True, 1)


def test_position_attitude_named_values_and_vehicle_time():
    t = Telemetry()
    assert math.isnan(t.altitude)
    t.update(mavlink.MAVLink_local_position_ned_message(2500, 1.0, 2.0, -3.0, 0.1, 0.2, -0.3))
    t.update(mavlink.MAVLink_attitude_message(2600, 0.1, -0.2, 1.0, 0.0, 0.0, 0.0))
    t.update(mavlink.MAVLink_named_value_float_message(2700, b"SWING_A", 0.25))
    t.update(mavlink.MAVLink_named_value_float_message(2700, b"EST_T", 4.7))
    assert t.position == (1.0, 2.0, -3.0) and t.altitude == 3.0
    assert t.attitude == pytest.approx((0.1, -0.2, 1.0))
    assert t.named == pytest.approx({"SWING_A": 0.25, "EST_T": 4.7})
    assert t.time_boot == pytest.approx(2.7)


def test_landed_state_and_home():
    t = Telemetry()
    t.update(mavlink.MAVLink_extended_sys_state_message(0, mavlink.MAV_LANDED_STATE_IN_AIR))
    t.update(mavlink.MAVLink_home_position_message(473977420, 85455940, 488000, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0))
    assert t.landed_state == "IN_AIR"
    assert t.home_global == pytest.approx((47.397742, 8.545594, 488.0))
