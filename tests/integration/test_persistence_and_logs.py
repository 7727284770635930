"""Parameters set over MAVLink are saved per instance and reloaded when the autopilot restarts."""

from pathlib import Path

from tests.integration.stack import Stack

SQUARE = Path(__file__).parents[2] / "docs" / "examples" / "square.toml"


def _value(out: str) -> float:
    """The value `python -m gcs param get|set` printed last."""
    return float(out.strip().splitlines()[-1])


def test_a_saved_parameter_survives_an_autopilot_restart(tmp_path):
    first = Stack(tmp_path / "run").start()
    try:
        obs = first.observer()
        code, out = first.gcs(obs, "param", "set", "MPC_XY_VEL_MAX", "4.5")
        assert code == 0 and _value(out) == 4.5, out
    finally:
        first.stop()
    second = Stack(tmp_path / "run").start()  # same folder: same parameter file
    try:
        obs = second.observer()
        code, out = second.gcs(obs, "param", "get", "MPC_XY_VEL_MAX")
        assert code == 0 and _value(out) == 4.5, out
        code, out = second.gcs(obs, "param", "get", "MPC_ACC_HOR")  # untouched ones keep their defaults
        assert code == 0 and _value(out) == 2, out
    finally:
        second.stop()
    fresh = Stack(tmp_path / "other").start()  # another folder starts from the defaults
    try:
        obs = fresh.observer()
        code, out = fresh.gcs(obs, "param", "get", "MPC_XY_VEL_MAX")
        assert code == 0 and _value(out) == 3, out
    finally:
        fresh.stop()


def test_a_plain_autopilot_run_writes_its_tlog_to_the_data_dir(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from pymavlink import mavutil

    from qspse.stack import child_env, free_instance

    def heartbeats() -> int:
        """HEARTBEATs in the tlog(s) written so far (flushed every 20 ms of wall time)."""
        n = 0
        for path in (tmp_path / "logs").glob(f"autopilot-{i}-*.tlog"):
            log = mavutil.mavlink_connection(str(path))
            while (msg := log.recv_match(type="HEARTBEAT")) is not None:
                n += msg.get_type() == "HEARTBEAT"
            log.close()
        return n

    i = free_instance()
    proc = subprocess.Popen(
        [sys.executable, "-m", "autopilot", "--instance", str(i)],
        env=child_env(QSPSE_DATA_DIR=str(tmp_path)),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    end = time.monotonic() + 120.0  # no simulator: it sends a HEARTBEAT on every link each wall second
    while heartbeats() < 3 and proc.poll() is None and time.monotonic() < end:
        time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    out = proc.communicate(timeout=60)[0]
    assert proc.returncode == 0, out
    logs = list((tmp_path / "logs").glob(f"autopilot-{i}-*.tlog"))
    assert len(logs) == 1, out
    assert str(tmp_path / "params" / f"instance-{i}.json") in out  # where its parameters are saved
    log = mavutil.mavlink_connection(str(logs[0]))
    kinds = []
    while (msg := log.recv_match()) is not None:
        kinds.append(msg.get_type())
    assert kinds.count("HEARTBEAT") >= 3, kinds


def test_an_uploaded_mission_survives_an_autopilot_restart(tmp_path):
    from gcs.mission_files import load_mission

    first = Stack(tmp_path / "run").start()
    try:
        code, out = first.gcs(first.observer(), "mission", "upload", str(SQUARE))
        assert code == 0, out
    finally:
        first.stop()
    second = Stack(tmp_path / "run").start()  # same folder: same mission file
    try:
        code, out = second.gcs(second.observer(), "mission", "download", str(tmp_path / "back.toml"))
        assert code == 0, out
    finally:
        second.stop()
    sent, back = load_mission(SQUARE), load_mission(tmp_path / "back.toml")
    assert [(i.command, i.frame) for i in back.items] == [(i.command, i.frame) for i in sent.items]
    for a, b in zip(sent.items, back.items):
        assert abs(a.x - b.x) < 1e-6 and abs(a.y - b.y) < 1e-6 and abs(a.z - b.z) < 1e-3
