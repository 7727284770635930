"""gcs.flight_log on tlogs written with pymavlink: frames converted to ENU, the second link's copy dropped,
simulator frames thinned, a cut-short file read up to its last whole record."""

import math
import struct

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from gcs.flight_log import SIM_COMPONENT, read_tlog


def _record(mav, msg, t_us: int) -> bytes:
    return struct.pack(">Q", t_us) + msg.pack(mav)


def _flight(path, seconds: float = 2.0) -> None:
    """1 kHz simulator frames moving east at 1 m/s; autopilot telemetry at 20 Hz on two links; one setpoint."""
    sim = mavlink.MAVLink(None, srcSystem=1, srcComponent=SIM_COMPONENT)
    ap = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    gcs = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    out = []
    for ms in range(int(seconds * 1000)):
        us, x = ms * 1000, ms * 1e-3
        out.append(_record(sim, mavlink.MAVLink_attitude_message(ms, 0.1, 0.2, 0.0, 0, 0, 0), us))
        out.append(_record(sim, mavlink.MAVLink_named_value_float_message(ms, b"SWING_A", 0.05), us))
        out.append(_record(sim, mavlink.MAVLink_named_value_float_message(ms, b"SWING_B", -0.02), us))
        if ms % 20 == 0:
            out.append(_record(sim, mavlink.MAVLink_named_value_float_message(ms, b"CABLE_L", 0.9), us))
            out.append(_record(sim, mavlink.MAVLink_named_value_float_message(ms, b"CABLE_T", 4.9), us))
        # north 0, east x, down -2: ENU (x, 0, 2)
        out.append(_record(sim, mavlink.MAVLink_local_position_ned_message(ms, 0.0, x, -2.0, 0.0, 1.0, 0.0), us))
        if ms % 50 == 0:
            for _link in range(2):
                out.append(_record(ap, mavlink.MAVLink_local_position_ned_message(ms, 0.0, x, -2.0, 0, 1, 0), us))
                out.append(_record(ap, mavlink.MAVLink_named_value_float_message(ms, b"EST_T", 4.5), us))
                out.append(_record(ap, mavlink.MAVLink_named_value_float_message(ms, b"EST_L", 0.88), us))
        if ms % 100 == 0:  # the reference: (x + 0.1, 0, 2) ENU
            out.append(
                _record(
                    ap,
                    mavlink.MAVLink_position_target_local_ned_message(
                        ms, 1, 3072, 0.0, x + 0.1, -2.0, 0, 1, 0, 0, 0, 0, 0, 0
                    ),
                    us,
                )
            )
        if ms % 500 == 0:
            mode = (4 << 16 | 3 << 24) if ms >= 1000 else (3 << 16)
            out.append(_record(ap, mavlink.MAVLink_heartbeat_message(2, 12, 128 | 1, mode, 4, 3), us))
    out.append(
        _record(
            gcs,
            mavlink.MAVLink_set_position_target_local_ned_message(
                0, 1, 1, 1, 0, 1.0, 2.0, -3.0, 0, 0, 0, 0, 0, 0, 0, 0
            ),
            1_500_000,
        )
    )
    path.write_bytes(b"".join(out))


def test_reads_truth_telemetry_and_commands(tmp_path):
    path = tmp_path / "f.tlog"
    _flight(path)
    log = read_tlog(path, truth_rate=100.0)
    assert not log.truncated and log.bad_bytes == 0
    assert 190 <= len(log.truth_pos) <= 201  # 1 kHz thinned to 100 Hz
    np.testing.assert_allclose(log.truth_pos.at(1.0), (1.0, 0.0, 2.0), atol=1e-6)  # NED -> ENU
    np.testing.assert_allclose(log.truth_euler.at(1.0), (0.1, -0.2, math.pi / 2), atol=1e-6)  # FRD/NED -> FLU/ENU
    assert len(log.pos) == 40  # 20 Hz for 2 s, the second link's copy dropped
    np.testing.assert_allclose(log.swing.at(1.0), (0.05, -0.02), atol=1e-6)
    assert len(log.cable) == 100  # CABLE_* always kept (50 Hz)
    np.testing.assert_allclose(log.cable.at(1.0), (0.9, 4.9), rtol=1e-6)
    np.testing.assert_allclose(log.estimates.at(1.0), (4.5, 0.88), rtol=1e-6)
    assert [m for _t, m, _a in log.modes] == ["POSCTL", "AUTO.LOITER"]
    np.testing.assert_allclose(log.setpoints.v[0], (2.0, 1.0, 3.0))  # NED (1, 2, -3) -> ENU
    assert len(log.references) == 20  # 10 Hz for 2 s
    np.testing.assert_allclose(log.references.at(1.0), (1.1, 0.0, 2.0), atol=1e-6)
    # load hangs 0.9 m below, swung by (alpha, beta): its height is 2 - 0.9 cos a cos b
    assert abs(log.load_pos().at(1.0)[2] - (2.0 - 0.9 * math.cos(0.05) * math.cos(-0.02))) < 1e-6
    ke = log.kinetic_energy(2.0, 0.5).at(1.0)
    assert abs(ke[0] - 1.0) < 1e-6  # 1/2 * 2 kg * (1 m/s)^2
    assert abs(ke[1] - 0.25) < 1e-3 and abs(ke[2] - ke[0] - ke[1]) < 1e-9  # the load moves with it


def test_cut_short_file_reads_to_its_last_whole_record(tmp_path):
    path = tmp_path / "f.tlog"
    _flight(path)
    whole = read_tlog(path)
    data = path.read_bytes()
    path.write_bytes(data[:-20])  # a writer killed in the middle of the last record
    cut = read_tlog(path)
    assert cut.truncated and cut.records == whole.records - 1
    assert len(cut.truth_pos) >= len(whole.truth_pos) - 1
