"""Several ground stations at once on one autopilot's GCS link: does every one get every parameter list?

Each ground station is its own process (a pymavlink `udpout` connection and our `ParamClient`)
that reads the whole parameter list again and again for --duration wall seconds. The figures:
lists complete / lists asked, per station and in all, and the slowest list.

    python bench/bench_many_gcs.py                     # own simulator + autopilot, 10 stations, 60 s
    python bench/bench_many_gcs.py --port 18570 --gcs 10 --duration 10   # against a running autopilot

One JSON line on stdout: {"stations": N, "lists_complete": C, "lists_asked": A, "failures": [...],
"slowest_s": S, "per_station": [...]}.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
ROOT = Path(__file__).resolve().parent.parent


def station(port: int, duration: float, system: int) -> dict:
    """One ground station: read the whole list until duration wall s have passed; its figures."""
    from pymavlink import mavutil

    from gcs.param_client import ParamClient, ParamError

    conn = mavutil.mavlink_connection(
        f"udpout:127.0.0.1:{port}", source_system=system, source_component=190, dialect="common"
    )
    conn.mav.heartbeat_send(6, 8, 0, 0, 4)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, ..., MAV_STATE_ACTIVE
    heartbeat = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=30.0)
    if heartbeat is None:
        return {"complete": 0, "asked": 1, "failures": ["no heartbeat"], "slowest_s": 0.0, "params": 0}
    client = ParamClient(conn, heartbeat.get_srcSystem(), heartbeat.get_srcComponent(), timeout=3.0, retries=5)
    complete = asked = 0
    slowest = 0.0
    failures: list[str] = []
    count = 0
    end = time.monotonic() + duration
    while time.monotonic() < end:
        asked += 1
        t0 = time.monotonic()
        try:
            values = client.fetch_all()
        except ParamError as e:
            failures.append(str(e))
            continue
        slowest = max(slowest, time.monotonic() - t0)
        count = max(count, len(values))
        complete += 1
    conn.close()
    return {"complete": complete, "asked": asked, "failures": failures, "slowest_s": slowest, "params": count}


def run_stations(port: int, stations: int, duration: float, budget: float) -> dict:
    """Start the stations as processes at once; their figures summed (a station past budget wall s is a failure)."""
    env = {
        **os.environ,
        "PYTHONUNBUFFERED": "1",
        "PYTHONPATH": os.pathsep.join(filter(None, (str(ROOT), os.environ.get("PYTHONPATH")))),
    }
    procs = [
        subprocess.Popen(
            [sys.executable, __file__, "--station", str(port), "--duration", str(duration), "--system", str(200 + k)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for k in range(stations)
    ]
    per: list[dict] = []
    end = time.monotonic() + budget
    for proc in procs:
        try:
            out, err = proc.communicate(timeout=max(end - time.monotonic(), 1.0))
            per.append(
                json.loads(out.strip().splitlines()[-1])
                if proc.returncode == 0
                else {"complete": 0, "asked": 1, "failures": [err[-500:]], "slowest_s": 0.0, "params": 0}
            )
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
            per.append(
                {
                    "complete": 0,
                    "asked": 1,
                    "failures": ["station still running after the budget"],
                    "slowest_s": 0.0,
                    "params": 0,
                }
            )
    return {
        "stations": stations,
        "lists_complete": sum(p["complete"] for p in per),
        "lists_asked": sum(p["asked"] for p in per),
        "failures": [f for p in per for f in p["failures"]],
        "slowest_s": max((p["slowest_s"] for p in per), default=0.0),
        "per_station": per,
    }


def main(argv: list[str] | None = None) -> int:
    """Parse options; run one station (--station) or all of them (against --port, else an own stack)."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--gcs", type=int, default=10, help="ground stations (default 10)")
    p.add_argument("--duration", type=float, default=60.0, help="wall seconds each station keeps reading (default 60)")
    p.add_argument("--port", type=int, default=None, help="the autopilot's GCS port (default: start an own stack)")
    p.add_argument("--station", type=int, default=None, metavar="PORT", help=argparse.SUPPRESS)
    p.add_argument("--system", type=int, default=255, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    if args.station is not None:
        print(json.dumps(station(args.station, args.duration, args.system)), flush=True)
        return 0
    budget = args.duration + 60.0
    if args.port is not None:
        result = run_stations(args.port, args.gcs, args.duration, budget)
    else:
        from qspse.stack import Stack, wait_heartbeat

        with tempfile.TemporaryDirectory() as folder, Stack(Path(folder), speed="1") as stack:
            wait_heartbeat(stack.ports.gcs_url, 30.0, stack).close()
            result = run_stations(stack.ports.gcs, args.gcs, args.duration, budget)
    print(json.dumps(result), flush=True)
    return 0 if not result["failures"] and result["lists_complete"] >= args.gcs else 1


if __name__ == "__main__":
    sys.exit(main())
