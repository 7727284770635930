"""CommandHandler: every command answered with one COMMAND_ACK, PX4 semantics, bad input refused."""

import math

from pymavlink.dialects.v20 import common as M

from autopilot.commander import Commander, Landed, VehicleState
from autopilot.commands import Clocks, CommandHandler
from autopilot.telemetry import TelemetryScheduler
from common.geo import DEFAULT_HOME, local_to_global
from common.modes import Mode

SYS = 3


def setup():
    cmd = Commander()
    cmd.on_frame(VehicleState(1.0, (0.0, 0.0, 0.15), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), 50.0)
    sched = TelemetryScheduler({0: 1.0, 30: 20.0})
    clocks = Clocks(now=1.0, wall=50.0)
    h = CommandHandler(
        cmd,
        sched,
        lambda: DEFAULT_HOME,
        clocks,
        SYS,
        1,
        lambda i: (
            [M.MAVLink_autopilot_version_message(0, 0, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 1)] if i == 148 else []
        ),
    )
    return cmd, sched, h


def long(command, *p, target=SYS):
    p = tuple(p) + (0.0,) * (7 - len(p))
    m = M.MAVLink_command_long_message(target, 1, command, 0, *p)
    m._header = M.MAVLink_header(m.id, srcSystem=255, srcComponent=190)
    return m


def ack(replies):
    acks = [r for r in replies if r.get_type() == "COMMAND_ACK"]
    assert len(acks) == 1
    assert acks[0].target_system == 255 and acks[0].target_component == 190
    return acks[0].result


def test_unsupported_and_not_ours():
    cmd, sched, h = setup()
    assert ack(h.handle(long(M.MAV_CMD_DO_FLIGHTTERMINATION, 1.0), 1.0)) == M.MAV_RESULT_UNSUPPORTED
    assert h.handle(long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, target=SYS + 1), 1.0) == []
    assert not cmd.armed


def test_arm_takeoff_amsl_and_modes():
    cmd, sched, h = setup()
    assert ack(h.handle(long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0), 1.0)) == M.MAV_RESULT_ACCEPTED and cmd.armed
    assert ack(h.handle(long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0), 1.0)) == M.MAV_RESULT_ACCEPTED  # retry
    assert ack(h.handle(long(M.MAV_CMD_COMPONENT_ARM_DISARM, 7.0), 1.0)) == M.MAV_RESULT_DENIED
    amsl = DEFAULT_HOME.alt_m + 0.15 + 2.0  # 2 m above home, param7 AMSL as PX4's
    r = h.handle(long(M.MAV_CMD_NAV_TAKEOFF, math.nan, 0, 0, math.nan, math.nan, math.nan, amsl), 1.0)
    assert ack(r) == M.MAV_RESULT_ACCEPTED and cmd.mode == Mode.TAKEOFF
    assert abs(cmd.nav.pending_takeoff() - 2.15) < 1e-9
    r = h.handle(long(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 2.0), 1.0)  # 2 m AMSL: underground
    assert ack(r) == M.MAV_RESULT_DENIED and "too low" in cmd.events[-1][1]
    r = h.handle(long(M.MAV_CMD_DO_SET_MODE, 1.0, 4.0, 3.0), 1.0)
    assert ack(r) == M.MAV_RESULT_ACCEPTED and cmd.mode == Mode.LOITER
    assert ack(h.handle(long(M.MAV_CMD_DO_SET_MODE, 1.0, 4.0, 0.0), 1.0)) == M.MAV_RESULT_DENIED
    assert ack(h.handle(long(M.MAV_CMD_DO_SET_MODE, 0.0, 3.0, 0.0), 1.0)) == M.MAV_RESULT_DENIED
    assert ack(h.handle(long(M.MAV_CMD_DO_SET_MODE, 1.0, math.nan, 0.0), 1.0)) == M.MAV_RESULT_DENIED
    assert ack(h.handle(long(M.MAV_CMD_DO_SET_MODE, 1.0, 6.0, 0.0), 1.0)) == M.MAV_RESULT_TEMPORARILY_REJECTED


def test_reposition_command_int_global_frame():
    cmd, sched, h = setup()
    cmd.arm(50.0, force=True)
    cmd.landed = Landed.IN_AIR
    lat, lon, alt = local_to_global(10.0, -5.0, 3.0, DEFAULT_HOME)  # 10 m east, 5 m south, 3 m up
    m = M.MAVLink_command_int_message(
        SYS,
        1,
        M.MAV_FRAME_GLOBAL_INT,
        M.MAV_CMD_DO_REPOSITION,
        0,
        0,
        -1.0,
        1.0,
        0.0,
        math.nan,
        round(lat * 1e7),
        round(lon * 1e7),
        alt,
    )
    m._header = M.MAVLink_header(m.id, srcSystem=255, srcComponent=190)
    assert ack(h.handle(m, 1.0)) == M.MAV_RESULT_ACCEPTED
    tx, ty, tz = cmd.nav.gen.target
    assert abs(tx - 10.0) < 0.02 and abs(ty + 5.0) < 0.02 and abs(tz - 3.0) < 1e-3
    assert cmd.mode == Mode.LOITER


def test_message_interval_and_request():
    cmd, sched, h = setup()
    assert ack(h.handle(long(M.MAV_CMD_SET_MESSAGE_INTERVAL, 30.0, 100_000.0), 1.0)) == M.MAV_RESULT_ACCEPTED
    assert sched.interval_us(30) == 100_000
    assert ack(h.handle(long(M.MAV_CMD_SET_MESSAGE_INTERVAL, 12345.0, 100.0), 1.0)) == M.MAV_RESULT_DENIED
    r = h.handle(long(M.MAV_CMD_GET_MESSAGE_INTERVAL, 30.0), 1.0)
    assert ack(r) == M.MAV_RESULT_ACCEPTED and r[1].interval_us == 100_000
    r = h.handle(long(M.MAV_CMD_REQUEST_MESSAGE, 148.0), 1.0)
    assert ack(r) == M.MAV_RESULT_ACCEPTED and r[1].get_type() == "AUTOPILOT_VERSION"
    assert ack(h.handle(long(M.MAV_CMD_REQUEST_MESSAGE, 9999.0), 1.0)) == M.MAV_RESULT_DENIED


def test_change_speed_sets_the_current_leg_speed_capped_and_refuses_bad_values():
    cmd, sched, h = setup()
    limit = cmd.nav.gen.limits.speed_xy
    assert ack(h.handle(long(M.MAV_CMD_DO_CHANGE_SPEED, 1.0, 0.7), 1.0)) == M.MAV_RESULT_ACCEPTED
    assert cmd.nav.gen.speed_xy == 0.7
    assert ack(h.handle(long(M.MAV_CMD_DO_CHANGE_SPEED, 1.0, -1.0), 1.0)) == M.MAV_RESULT_ACCEPTED
    assert cmd.nav.gen.speed_xy == 0.7  # -1: no change
    assert ack(h.handle(long(M.MAV_CMD_DO_CHANGE_SPEED, 0.0, 99.0), 1.0)) == M.MAV_RESULT_ACCEPTED
    assert cmd.nav.gen.speed_xy == limit  # capped at MPC_XY_VEL_MAX
    assert ack(h.handle(long(M.MAV_CMD_DO_CHANGE_SPEED, 3.0, 0.3), 1.0)) == M.MAV_RESULT_ACCEPTED
    assert cmd.nav.gen.speed_down == 0.3
    for p1, p2 in ((1.0, 0.0), (1.0, math.nan), (2.0, 1.0), (math.nan, 1.0)):
        assert ack(h.handle(long(M.MAV_CMD_DO_CHANGE_SPEED, p1, p2), 1.0)) == M.MAV_RESULT_DENIED
    assert cmd.nav.gen.speed_xy == limit and "Change speed" in cmd.events[-1][1]
