"""The per-period datagram: message order, rates, wire frames and simulated time."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sitl.core import SimCore
from sitl.options import SimOptions


def _parse(data: bytes) -> list:
    return mavlink.MAVLink(None).parse_buffer(data)


def _kinds(msgs) -> list[str]:
    return [m.name if m.get_type() == "NAMED_VALUE_FLOAT" else m.get_type() for m in msgs]


def _by_kind(data: bytes) -> dict:
    msgs = _parse(data)
    return dict(zip(_kinds(msgs), msgs))


def test_first_frame_has_heartbeat_swing_cable_and_position_last():
    core = SimCore(SimOptions())
    msgs = _parse(core.frame())
    assert _kinds(msgs) == ["HEARTBEAT", "ATTITUDE", "SWING_A", "SWING_B", "CABLE_L", "CABLE_T", "LOCAL_POSITION_NED"]
    assert all(m.get_srcSystem() == 1 and m.get_srcComponent() == 51 for m in msgs)


def test_heartbeat_each_sim_second_cable_truth_at_its_rate():
    core = SimCore(SimOptions(cable_rate=50.0))
    seen = {}
    for _ in range(2001):
        for kind in _kinds(_parse(core.frame())):
            seen.setdefault(kind, []).append(core.t_us)
        core.advance()
    assert seen["HEARTBEAT"] == [0, 1_000_000, 2_000_000]
    assert len(seen["CABLE_L"]) == len(seen["CABLE_T"]) == 101  # every 20 ms over 2 s, both ends
    assert len(seen["ATTITUDE"]) == len(seen["LOCAL_POSITION_NED"]) == 2001


def test_no_load_no_swing_or_cable_messages():
    core = SimCore(SimOptions(load_mass=0.0))
    assert _kinds(_parse(core.frame())) == ["HEARTBEAT", "ATTITUDE", "LOCAL_POSITION_NED"]


def test_values_are_converted_to_ned_frd_and_stamped_with_sim_time():
    core = SimCore(SimOptions(scenario="hover", ground=False))
    core.plant.reset(
        pos=(1.0, 2.0, 3.0), vel=(0.1, 0.2, 0.3), euler=(0.1, 0.2, 0.3), rates=(0.01, 0.02, 0.03), swing=(0.2, -0.1)
    )
    core.t_us = 1_234_000
    msgs = _by_kind(core.frame())
    pos, att = msgs["LOCAL_POSITION_NED"], msgs["ATTITUDE"]
    assert (pos.x, pos.y, pos.z) == pytest.approx((2.0, 1.0, -3.0))
    assert (pos.vx, pos.vy, pos.vz) == pytest.approx((0.2, 0.1, -0.3))
    assert (att.roll, att.pitch, att.yaw) == pytest.approx((0.1, -0.2, math.pi / 2 - 0.3), abs=1e-6)
    assert (att.rollspeed, att.pitchspeed, att.yawspeed) == pytest.approx((0.01, -0.02, -0.03), abs=1e-6)
    assert (msgs["SWING_A"].value, msgs["SWING_B"].value) == pytest.approx((0.2, -0.1), abs=1e-6)
    assert all(m.time_boot_ms == 1234 for m in msgs.values() if hasattr(m, "time_boot_ms"))


def test_cable_truth_is_the_static_stretch_when_hanging():
    core = SimCore(SimOptions(scenario="hover"))
    msgs = _by_kind(core.frame())
    p = core.plant.params
    assert msgs["CABLE_L"].value == pytest.approx(p.L0 + p.m * p.g / p.k, abs=1e-4)
    assert msgs["CABLE_T"].value == pytest.approx(p.m * p.g, rel=1e-3)


@pytest.mark.parametrize(
    "key, opts",
    [
        (None, {"scenario": "case2"}),
        (bytes(range(32)), {"scenario": "case2"}),
        (None, {"scenario": "hover", "load_mass": 0.0}),  # no load: no swing nor cable packets
        (None, {"scenario": "case2", "rate": 250.0, "substeps": 4}),  # the cable every 5th frame
    ],
)
def test_frames_are_the_bytes_pymavlink_packs_unsigned_and_signed(key, opts):
    """Each packet of a frame, through 300 frames (the sequence wraps), re-packed by pymavlink from its decoded
    fields with the same sequence number (and signature timestamp) gives the same bytes."""
    core = SimCore(SimOptions(key=key, **opts))
    parser = mavlink.MAVLink(None)
    if key is not None:
        parser.signing.secret_key = key
    packer = mavlink.MAVLink(None, srcSystem=1, srcComponent=51)
    if key is not None:
        packer.signing.secret_key, packer.signing.sign_outgoing = key, True
    seqs = []
    for _ in range(300):
        for msg in parser.parse_buffer(core.frame()) or []:
            assert msg.get_type() != "BAD_DATA"
            packer.seq = msg.get_seq()
            if key is not None:
                packer.signing.timestamp = int.from_bytes(msg.get_msgbuf()[-12:-6], "little") - 1
            assert msg.pack(packer) == bytes(msg.get_msgbuf())
            seqs.append(msg.get_seq())
        core.advance()
    assert all(b == (a + 1) % 256 for a, b in zip(seqs, seqs[1:]))


@pytest.mark.parametrize("load_mass", [None, 0.0])
def test_a_zero_tail_is_dropped_as_pymavlink_drops_it(load_mass):
    """A yaw rate or down velocity of +0 (or a float32 ending in a zero byte) ends the payload in zeros, which
    MAVLink 2 drops: the frame's packets are still pymavlink's bytes, with their sequence numbers in order."""
    opts = SimOptions(scenario="hover", ground=False) if load_mass is None else SimOptions(load_mass=load_mass)
    core = SimCore(opts)
    parser = mavlink.MAVLink(None)
    packer = mavlink.MAVLink(None, srcSystem=1, srcComponent=51)
    seqs, short = [], 0
    for i, (r, vz) in enumerate([(0.0, 0.0), (0.0, 0.5), (0.5, 0.0), (1e-39, -0.0), (-0.0, 2.0**-126), (0.5, 0.5)]):
        core.plant.reset(pos=(1.0, 2.0, 3.0), vel=(0.1, 0.2, -vz), euler=(0.1, 0.2, 0.3), rates=(0.01, 0.02, -r))
        core.t_us = i * 1000
        for msg in parser.parse_buffer(core.frame()) or []:
            assert msg.get_type() != "BAD_DATA"
            packer.seq = msg.get_seq()
            assert msg.pack(packer) == bytes(msg.get_msgbuf())
            if msg.get_type() in ("ATTITUDE", "LOCAL_POSITION_NED"):
                short += len(msg.get_msgbuf()) - 12 < msg.unpacker.size
            seqs.append(msg.get_seq())
    assert short == 6  # both zero tails in the first frame, one in each of the next four
    assert all(b == (a + 1) % 256 for a, b in zip(seqs, seqs[1:]))
