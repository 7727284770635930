"""Ctrl-C during `qspse demo`: exit code 130, both children gone, the tlog so far readable."""

import os
import signal
import subprocess
import sys
from pathlib import Path

from gcs.flight_log import read_tlog
from qspse.stack import child_env, free_instance


def test_ctrl_c_stops_the_demo_and_its_processes(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "qspse.cli", "demo", "--out", str(out), "--instance", str(free_instance())],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
        env=child_env(),  # else its lines reach the pipe only when it exits
    )
    try:
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if "vehicle: Mode: AUTO.TAKEOFF" in line:  # flying
                break
        pids = [int(p) for p in Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()]
        assert len(pids) == 2, "".join(lines)
        os.killpg(proc.pid, signal.SIGINT)
        rest = proc.communicate(timeout=120)[0]
        assert proc.returncode == 130, "".join(lines) + rest
        assert "interrupted" in rest
        assert not [
            p
            for p in pids
            if os.path.exists(f"/proc/{p}") and "zombie" not in Path(f"/proc/{p}/status").read_text().lower()
        ]
        log = read_tlog(out / "autopilot.tlog")
        assert (
            log.records > 0 and log.bad_bytes == 0 and any("AUTO.TAKEOFF" in text for _t, _s, text in log.statustexts)
        )
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
