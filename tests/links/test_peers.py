"""Links as PX4 keeps them, with real processes: the partner is not stolen, replies go to the asker,
messages for other systems are not handled, and ten ground stations read the parameter list at once."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from wire import RawPeer, heartbeat, request_message

from gcs.vehicle import Vehicle
from qspse.stack import wait_heartbeat

ROOT = Path(__file__).resolve().parents[2]
VERSION = 148  # MAVLINK_MSG_ID_AUTOPILOT_VERSION


def _from_vehicle(msgs: list, sysid: int, kind: str) -> list:
    return [m for m in msgs if m.get_type() == kind and m.get_srcSystem() == sysid]


def test_a_strangers_datagram_does_not_take_the_stream(make_stack):
    stack = make_stack(speed="1")
    sysid = stack.i + 1
    gcs = RawPeer(stack.ports.gcs)  # the real ground station: talks once, then only listens
    stranger = RawPeer(stack.ports.gcs, sysid=77, compid=190)
    try:
        gcs.hello()
        stranger.send(heartbeat())
        stranger.send(request_message(sysid, VERSION))
        seen = gcs.read(3.0)  # the partner says nothing meanwhile: the stream must stay with it
        assert _from_vehicle(seen, sysid, "HEARTBEAT")
        assert len(_from_vehicle(seen, sysid, "ATTITUDE")) >= 20
        assert not [m for m in seen if m.get_type() == "COMMAND_ACK"], "the stranger's ACK went to the stranger"
        assert stranger.ack(512), "MAV_CMD_REQUEST_MESSAGE answered to the asker"
        gcs.send(request_message(sysid, VERSION))
        assert gcs.ack(512), "the partner's own command is acknowledged to it"
        stranger.read(7.0)  # silent for longer than a secondary peer is kept
        late = stranger.read(1.5)
        assert not _from_vehicle(late, sysid, "ATTITUDE"), "a silent stranger stops getting the stream"
        assert _from_vehicle(gcs.read(1.5), sysid, "ATTITUDE"), "the silent partner keeps it"
    finally:
        gcs.close()
        stranger.close()


def test_messages_for_another_system_or_component_are_not_handled(make_stack):
    stack = make_stack()
    sysid = stack.i + 1
    peer = RawPeer(stack.ports.gcs)
    try:
        peer.hello()
        peer.send(request_message(sysid + 40, VERSION))
        peer.send(request_message(sysid, VERSION, compid=100))  # a camera this vehicle does not have
        assert not peer.acks(512, 2.0)
        peer.send(request_message(sysid, VERSION, compid=0))  # component broadcast
        assert peer.ack(512)
    finally:
        peer.close()


def test_several_ground_stations_each_get_their_acks(make_stack):
    stack = make_stack()
    first = wait_heartbeat(stack.ports.gcs_url, 30.0, stack)
    second = Vehicle.connect(stack.ports.gcs_url)
    try:
        second.wait_vehicle(10.0)  # a secondary peer gets the stream too
        for vehicle in (first, second, first, second):
            vehicle.command(512, (float(VERSION),), timeout=1.0, retries=3)  # raises unless acknowledged
    finally:
        first.close()
        second.close()


def test_ten_ground_stations_each_get_every_parameter_list(make_stack):
    stack = make_stack(speed="1")
    wait_heartbeat(stack.ports.gcs_url, 30.0, stack).close()
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    out = subprocess.run(
        [
            sys.executable,
            str(ROOT / "bench" / "bench_many_gcs.py"),
            "--port",
            str(stack.ports.gcs),
            "--gcs",
            "10",
            "--duration",
            "10",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=240,
        check=False,
    )
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["failures"] == [], result["failures"][:3]
    per = result["per_station"]
    assert len(per) == 10 and all(p["complete"] >= 1 for p in per), per
    assert len({p["params"] for p in per}) == 1 and per[0]["params"] > 100
    assert result["lists_complete"] == result["lists_asked"]
