"""Hostile packets against the real autopilot process: each is answered (NAK, STATUSTEXT), none ends it."""

from __future__ import annotations

import math

from harness import State, said
from pymavlink.dialects.v20 import common as M

NAN, INF = math.nan, math.inf
ATTITUDE = 30
HOVER = State(pos=(0.0, 0.0, 2.0), vel=(0.01, 0.0, 0.0))  # in the air, moving a little: taken over at boot
GROUND = State()


def _ground(sim, seconds=0.3):
    return sim.run(GROUND, seconds)


def test_get_message_interval_out_of_its_field_is_denied_not_a_crash(scripted):
    sim, ap = scripted
    c = ap.client
    _ground(sim)
    for bad in (70000.0, -1.0, 1e9, NAN, INF):
        assert c.command(M.MAV_CMD_GET_MESSAGE_INTERVAL, bad, every=lambda: sim.frame(GROUND)) == M.MAV_RESULT_DENIED
    assert c.command(M.MAV_CMD_GET_MESSAGE_INTERVAL, ATTITUDE, every=lambda: sim.frame(GROUND)) == M.MAV_RESULT_ACCEPTED
    assert ap.alive() and sim.frame(GROUND) is not None


def test_a_one_microsecond_interval_is_capped_at_ten_milliseconds(scripted):
    sim, ap = scripted
    c = ap.client
    _ground(sim)

    def step():
        return sim.frame(GROUND)

    assert c.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, ATTITUDE, 1.0, every=step) == M.MAV_RESULT_ACCEPTED
    c.last.pop("MESSAGE_INTERVAL", None)
    assert c.command(M.MAV_CMD_GET_MESSAGE_INTERVAL, ATTITUDE, every=step) == M.MAV_RESULT_ACCEPTED
    assert c.wait(lambda: "MESSAGE_INTERVAL" in c.last, 5.0, every=step)
    assert c.last["MESSAGE_INTERVAL"].interval_us == 10_000
    for bad in ((ATTITUDE, -2.0), (1e9, 1000.0), (ATTITUDE, INF), (-5.0, 1000.0)):
        assert c.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, *bad, every=step) == M.MAV_RESULT_DENIED


def test_takeoff_and_reposition_beyond_the_limits_are_denied_with_a_reason(scripted):
    sim, ap = scripted
    c = ap.client
    _ground(sim)

    def step():
        return sim.frame(GROUND)

    assert c.command(M.MAV_CMD_NAV_TAKEOFF, *(NAN,) * 6, 1e9, every=step) == M.MAV_RESULT_DENIED
    assert c.command(M.MAV_CMD_NAV_TAKEOFF, *(NAN,) * 6, INF, every=step) == M.MAV_RESULT_DENIED
    assert c.command(M.MAV_CMD_DO_REPOSITION, -1.0, 0, 0, NAN, 1e9, 8.5, 490.0, every=step) == M.MAV_RESULT_DENIED
    assert c.command(M.MAV_CMD_DO_REPOSITION, -1.0, 0, 0, NAN, NAN, 8.5, 490.0, every=step) == M.MAV_RESULT_DENIED
    c.pump(0.3)
    text = said(c)
    assert "Takeoff denied" in text and "limit" in text and "Reposition denied" in text
    assert "out of range" in text and "both horizontal coordinates" in text


def test_a_frame_with_non_finite_or_huge_values_is_a_sensor_fault_not_a_crash(scripted):
    sim, ap = scripted
    _ground(sim)
    for bad in (
        State(euler=(INF, 0.0, 0.0)),
        State(swing=(INF, 0.0)),
        State(pos=(NAN, 0.0, 0.15)),
        State(pos=(1e9, 0.0, 0.15)),
        State(vel=(0.0, -INF, 0.0)),
    ):
        answer = sim.frame(bad)
        assert answer is not None and answer.mode == 0  # answered (the last command), not flown on
    assert sim.run(GROUND, 0.2) is not None
    ap.client.pump(0.3)
    assert "Simulator frame refused" in said(ap.client)


def test_a_time_jump_in_flight_is_a_fault_the_vehicle_keeps_flying_and_telemetry_flows(scripted):
    sim, ap = scripted
    c = ap.client
    sim.t_us = 10_000_000
    sim.run(HOVER, 0.5)  # flying, holding
    t_before = sim.t_us
    for t_us in (0, 10**12 // 1000 * 1000, 4_000_000_000):  # time 0, far in the future
        answer = sim.frame(HOVER, t_us=t_us)
        assert answer is not None and answer.mode & 128  # still armed, answered
    sim.t_us = t_before
    last = sim.run(HOVER, 0.5)
    assert last.mode & 128 and max(last.controls[:4]) > 0.2  # flying, not idle
    n = len(c.log)
    c.pump(0.5)
    sim.run(HOVER, 1.5)
    c.pump(0.3)
    kinds = {m.get_type() for m in c.log[n:]}
    assert {"HEARTBEAT", "ATTITUDE", "LOCAL_POSITION_NED"} <= kinds  # the stream did not stop
    assert "jump" in said(c) and c.armed


def test_simulator_silence_in_flight_lands_and_on_the_ground_cuts_the_motors(scripted):
    sim, ap = scripted
    c = ap.client

    def step():
        return sim.frame(GROUND)

    sim.t_us = 10_000_000
    sim.run(HOVER, 0.3)  # flying
    assert c.wait(lambda: "simulator data lost" in said(c), 30.0)  # no frames for COM_SIM_LOSS_T (wall)
    assert c.wait(lambda: c.mode == 0x06040000, 5.0)  # AUTO.LAND, heartbeats on the wall clock meanwhile
    assert sim.frame(HOVER) is not None  # data back: landing goes on
    assert c.wait(lambda: "Simulator data regained" in said(c), 5.0, every=lambda: sim.frame(HOVER))
    ap.client.texts.clear()
    # on the ground, armed at idle: silence disarms
    sim.run(GROUND, 0.3)
    assert c.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 21196.0, every=step) == M.MAV_RESULT_ACCEPTED
    assert c.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0, every=step) == M.MAV_RESULT_ACCEPTED
    assert c.wait(lambda: "Disarmed: simulator data lost on the ground" in said(c), 30.0)
    assert c.wait(lambda: not c.armed, 5.0)


def test_only_the_simulator_is_heard_on_the_simulator_link(scripted):
    import socket

    sim, ap = scripted
    _ground(sim)
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        frames = sim.encoder.encode(5_000_000_000 % 2**32, State(pos=(NAN, 0.0, 0.0)))
        for _ in range(50):
            stranger.sendto(frames, sim.autopilot)
        stranger.sendto(b"\xfd\xff" * 500, sim.autopilot)
        assert sim.run(GROUND, 0.3) is not None
        ap.client.pump(0.3)
        assert "Simulator frame refused" not in said(ap.client)  # never looked at
    finally:
        stranger.close()


def test_a_restarted_autopilot_under_a_flying_vehicle_takes_over_in_a_hold(scripted):
    sim, ap = scripted
    c = ap.client
    sim.t_us = 30_000_000  # the simulator has been running: the vehicle is in the air, moving a little
    moving = State(pos=(1.0, 2.0, 2.0), vel=(0.01, 0.0, 0.0))
    answer = sim.run(moving, 0.3)
    assert answer.mode & 128 and max(answer.controls[:4]) > 0.2  # flying, not disarmed
    holds = (0x00030000, 0x03040000)  # POSCTL (no sticks) or AUTO.LOITER: both hold the position
    assert c.wait(lambda: "HEARTBEAT" in c.last and c.armed and c.mode in holds, 10.0, every=lambda: sim.frame(moving))
    assert "taking over in a hold" in said(c)


def test_a_local_item_at_1e30_m_is_refused_at_upload_and_the_autopilot_survives_restarts(scripted):
    sim, ap = scripted
    c = ap.client
    step = lambda: sim.frame(GROUND)  # noqa: E731
    _ground(sim)
    c.last.pop("MISSION_ACK", None)
    c.send(M.MAVLink_mission_count_message(c.sysid, 1, 1, 0))
    assert c.wait(lambda: "MISSION_REQUEST_INT" in c.last or "MISSION_REQUEST" in c.last, 10.0, every=step)
    c.send(
        M.MAVLink_mission_item_message(
            c.sysid, 1, 0, M.MAV_FRAME_LOCAL_NED, M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, NAN, 1e30, 0.0, -2.0, 0
        )
    )
    assert c.wait(lambda: "MISSION_ACK" in c.last, 10.0, every=step)
    assert c.last["MISSION_ACK"].type == M.MAV_MISSION_INVALID_PARAM5_X
    c.last.pop("MISSION_COUNT", None)
    c.send(M.MAVLink_mission_request_list_message(c.sysid, 1, 0))
    assert c.wait(lambda: "MISSION_COUNT" in c.last, 10.0, every=step) and c.last["MISSION_COUNT"].count == 0
    ap.stop()
    (ap.folder / "mission.json").write_text(
        '{"items": [{"seq": 0, "frame": 1, "command": 16, "param1": 0, "param2": 0, "param3": 0, "param4": 0, '
        '"x": 1e30, "y": 0, "z": -2, "autocontinue": 1, "current": 0}]}'
    )  # as an older version saved it
    ap.client.texts.clear()
    sim.autopilot = None
    ap.start()
    sim.wait_autopilot()  # the new autopilot's address
    assert c.wait(lambda: "no mission loaded" in said(c), 20.0, every=step)
    assert ap.alive() and sim.frame(GROUND) is not None
