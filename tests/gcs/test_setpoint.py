"""Offboard setpoints leave the GCS in NED with the feed-forward terms and the right type_mask."""

import pytest
from pymavlink.dialects.v20 import common as mavlink

from gcs.trajectories import TrajectoryPoint
from gcs.vehicle import SETPOINT_MASK, SETPOINT_MASK_NO_YAW, Setpoint


def test_enu_point_becomes_ned_setpoint():
    sp = Setpoint.from_enu(TrajectoryPoint((1.0, 2.0, 3.0), (0.1, 0.2, 0.3), (0.01, 0.02, 0.03)), yaw=0.5)
    assert sp.pos == (2.0, 1.0, -3.0)
    assert sp.vel == pytest.approx((0.2, 0.1, -0.3))
    assert sp.acc == pytest.approx((0.02, 0.01, -0.03))


def test_type_mask_uses_position_velocity_acceleration_and_optionally_yaw():
    used = (
        mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
        | mavlink.POSITION_TARGET_TYPEMASK_FORCE_SET
    )
    assert SETPOINT_MASK & used == 0 and SETPOINT_MASK_NO_YAW & used == 0
    assert SETPOINT_MASK & mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE == 0
    assert SETPOINT_MASK_NO_YAW & mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
