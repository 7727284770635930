"""A small run of our own fuzzer (bench/fuzz_autopilot.py, the large run) in the suite: a few hundred
hostile packets on every port against the real simulator + autopilot with the vehicle hovering."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

PACKETS = 400
HOVER_TOLERANCE_M = 0.1


def _fuzzer():
    path = Path(__file__).parents[2] / "bench" / "fuzz_autopilot.py"
    spec = importlib.util.spec_from_file_location("fuzz_autopilot", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look themselves up there
    spec.loader.exec_module(module)
    return module


def test_hostile_packets_on_every_port_leave_the_vehicle_hovering(tmp_path):
    fuzz = _fuzzer()
    target = fuzz.HoveringTarget(tmp_path)
    try:
        report = fuzz.fuzz(target, PACKETS, check_every=100)
    finally:
        target.close()
    assert report.packets >= PACKETS * 0.9, report.line()  # hypothesis may stop a little short of its budget
    assert report.crashes == 0 and report.hangs == 0, report.line()
    assert report.hover_error_m <= HOVER_TOLERANCE_M, report.line()
    assert "Traceback" not in (tmp_path / "autopilot.log").read_text()
    assert "Traceback" not in (tmp_path / "sitl.log").read_text()
