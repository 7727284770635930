import math

import pytest
from pymavlink.dialects.v20 import common as M

from autopilot.offboard import IGNORE_ACC, IGNORE_POS, IGNORE_VEL, IGNORE_YAW, IGNORE_YAW_RATE, setpoint_from_local_ned


def msg(
    mask,
    frame=M.MAV_FRAME_LOCAL_NED,
    pos=(1.0, 2.0, -3.0),
    vel=(0.1, 0.2, -0.3),
    acc=(0.01, 0.02, -0.03),
    yaw=0.0,
    yaw_rate=0.5,
):
    return M.MAVLink_set_position_target_local_ned_message(0, 1, 1, frame, mask, *pos, *vel, *acc, yaw, yaw_rate)


def test_ned_to_enu_under_type_mask():
    sp = setpoint_from_local_ned(msg(IGNORE_YAW_RATE), yaw_now=0.0)
    assert sp.pos == (2.0, 1.0, 3.0) and sp.vel == pytest.approx((0.2, 0.1, 0.3))
    assert sp.acc == pytest.approx((0.02, 0.01, 0.03))
    assert sp.yaw == pytest.approx(math.pi / 2)  # facing north in NED = psi pi/2 in ENU
    assert sp.yaw_rate is None
    sp = setpoint_from_local_ned(msg(IGNORE_POS | IGNORE_ACC | IGNORE_YAW), yaw_now=0.0)
    assert sp.pos is None and sp.acc is None and sp.yaw is None and sp.yaw_rate == -0.5


def test_refusals_say_why():
    with pytest.raises(ValueError, match="not finite"):
        setpoint_from_local_ned(msg(IGNORE_VEL | IGNORE_ACC, pos=(math.nan, 0.0, 0.0)), 0.0)
    with pytest.raises(ValueError, match="all three axes"):
        setpoint_from_local_ned(msg(0b001 | IGNORE_VEL), 0.0)
    with pytest.raises(ValueError, match="ignores everything"):
        setpoint_from_local_ned(msg(IGNORE_POS | IGNORE_VEL | IGNORE_ACC | IGNORE_YAW | IGNORE_YAW_RATE), 0.0)
    with pytest.raises(ValueError, match="frame"):
        setpoint_from_local_ned(msg(0, frame=M.MAV_FRAME_GLOBAL), 0.0)


def test_body_ned_velocity_turns_with_heading():
    # vehicle facing north (psi = pi/2): body forward = north
    sp = setpoint_from_local_ned(
        msg(IGNORE_POS | IGNORE_ACC | IGNORE_YAW, frame=M.MAV_FRAME_BODY_NED, vel=(1.0, 0.0, 0.0)), yaw_now=math.pi / 2
    )
    assert sp.vel == pytest.approx((0.0, 1.0, 0.0))
    # facing east (psi = 0): body forward = east, body right = south
    sp = setpoint_from_local_ned(
        msg(IGNORE_POS | IGNORE_ACC | IGNORE_YAW, frame=M.MAV_FRAME_BODY_NED, vel=(1.0, 1.0, 0.0)), yaw_now=0.0
    )
    assert sp.vel == pytest.approx((1.0, -1.0, 0.0), abs=1e-12)
