"""`qspse demo [--out DIR]`: simulator and autopilot as child processes, the scripted flight, the report."""

from __future__ import annotations

import argparse
import json
import time
from datetime import UTC, datetime
from pathlib import Path

HELP = (
    "fly the demo (takeoff lifting the load, the paper's case 1 point, the case 3 spiral, return, land) "
    "over the real processes and write tlog, figures and a summary"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments: --out, --speed, --instance."""
    from qspse.stack import speed

    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder for the logs, figures and summary (default: ./qspse-demo-<UTC time>)",
    )
    parser.add_argument(
        "--speed",
        default="max",
        type=speed,
        help="simulator speed over real time in lockstep: a number or max (default max)",
    )
    parser.add_argument(
        "--instance",
        type=int,
        default=None,
        help="instance (ports + i); default: 0 if its ports are free, else a free one in 100..179",
    )


def _instance(requested: int | None) -> int:
    from qspse.stack import free_instance, instance_free

    if requested is not None:
        if not instance_free(requested):
            raise SystemExit(f"qspse demo: the ports of instance {requested} are in use")
        return requested
    return 0 if instance_free(0) else free_instance()


def run(args: argparse.Namespace) -> int:
    """Fly, stop the processes, write the report and the summary; 0 on success, 1 on a failed flight, 130 on Ctrl-C."""
    from gcs.flight_log import read_tlog
    from gcs.report import write_report
    from qspse.demo import DemoFlight, summarize, summary_dicts, summary_markdown
    from qspse.stack import Stack, handle_sigterm, wait_heartbeat
    from sitl.physics import PlantParams

    out = args.out or Path(f"qspse-demo-{datetime.now(UTC):%Y%m%d-%H%M%S}")
    handle_sigterm()
    stack = Stack(out, _instance(args.instance), speed=args.speed)
    print(
        f"qspse demo: simulator and autopilot, instance {stack.instance}, speed {args.speed}; logs in {out}/",
        flush=True,
    )
    wall0 = time.monotonic()
    phases, code = [], 0
    try:
        with stack:
            vehicle = wait_heartbeat(stack.ports.gcs_url, 30.0, stack)
            vehicle.on_statustext = lambda sev, text: print(f"  vehicle: {text}", flush=True)
            flight = DemoFlight(vehicle, progress=lambda line: print(line, flush=True))
            try:
                phases = flight.fly()
            except Exception as exc:  # a refused command, a timeout, a dead child: report what there is
                print(f"qspse demo: flight failed in {flight.phase_name or 'start-up'}: {exc}", flush=True)
                phases, code = flight.phases, 1
            finally:
                vehicle.close()
    except KeyboardInterrupt:
        print(
            f"\nqspse demo: interrupted; simulator and autopilot stopped; partial logs in {out}/ "
            f"(figures: python -m gcs report {stack.tlog})",
            flush=True,
        )
        return 130
    except (RuntimeError, TimeoutError) as exc:
        print(f"qspse demo: {exc}", flush=True)
        return 1
    wall = time.monotonic() - wall0
    print(
        "simulator and autopilot stopped (exit codes "
        + ", ".join(f"{k} {v}" for k, v in stack.exit_codes.items())
        + "); writing the report ...",
        flush=True,
    )
    try:
        log = read_tlog(stack.tlog)
        pp = PlantParams()
        write_report(log, stack.tlog, out, pp.M, pp.m)
    except KeyboardInterrupt:
        print(f"\nqspse demo: interrupted while writing the report; logs in {out}/", flush=True)
        return 130
    rows = summarize(log, phases)
    (out / "summary.md").write_text("# qspse demo\n\n" + summary_markdown(rows, wall))
    (out / "summary.json").write_text(
        json.dumps(
            {
                "phases": summary_dicts(rows),
                "wall_s": wall,
                "exit_codes": stack.exit_codes,
                "tlog_records": log.records,
                "tlog_truncated": log.truncated,
                "tlog_bad_bytes": log.bad_bytes,
            },
            indent=1,
        )
    )
    print()
    print(summary_markdown(rows, wall))
    print(f"report: {out / 'index.html'}  summary: {out / 'summary.md'}  tlog: {stack.tlog}", flush=True)
    return code
