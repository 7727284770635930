"""`python -m sitl` as a real process over loopback UDP, driven by this test speaking the wire contract."""

import csv
import re
import socket
import subprocess
import sys
import time

from pymavlink.dialects.v20 import common as mavlink

from qspse.stack import child_env

BASE = 190  # instances 190.. keep clear of other suites' ports
WALL_S = 120.0  #: wall s a child may take to reach a state: generous (a loaded 2-core machine), never a pass/fail time


def _start(instance: int, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "sitl", "--instance", str(instance), *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=child_env(),
    )


def _stop(proc: subprocess.Popen) -> str:
    proc.terminate()
    _, err = proc.communicate(timeout=60)
    return err


class Peer:
    """A minimal autopilot stand-in: heartbeats and HIL_ACTUATOR_CONTROLS, as the contract says."""

    def __init__(self, instance: int) -> None:
        self.addr = ("127.0.0.1", 4560 + instance)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.mav = mavlink.MAVLink(None, srcSystem=1 + instance, srcComponent=1)
        self.rx = mavlink.MAVLink(None)

    def hello(self) -> None:
        self.sock.sendto(mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3).pack(self.mav), self.addr)

    def frame(self, timeout: float = 30.0) -> list | None:
        self.sock.settimeout(timeout)
        try:
            data, _ = self.sock.recvfrom(4096)
        except TimeoutError:
            return None
        return self.rx.parse_buffer(data)

    def answer(self, frame: list, level: float, armed: bool = True) -> None:
        t_us = frame[-1].time_boot_ms * 1000
        msg = mavlink.MAVLink_hil_actuator_controls_message(t_us, [level] * 4 + [0.0] * 12, 128 if armed else 0, 0)
        self.sock.sendto(msg.pack(self.mav), self.addr)

    def send_raw(self, data: bytes) -> None:
        self.sock.sendto(data, self.addr)


def _wait_bound(peer: Peer, proc: subprocess.Popen) -> None:
    """Greet until the simulator answers (it binds once its imports are done: seconds on a loaded machine)."""
    end = time.monotonic() + WALL_S
    while time.monotonic() < end and proc.poll() is None:
        peer.hello()
        if peer.frame(timeout=0.1) is not None:
            return
    raise AssertionError("simulator never answered: " + _stop(proc))


def test_lockstep_silent_until_greeted_one_period_per_answer_resend_and_bad_input():
    inst = BASE
    proc = _start(inst, "--speed", "max")
    peer = Peer(inst)
    try:
        time.sleep(0.3)
        assert peer.frame(timeout=0.3) is None  # nothing before it has heard the autopilot
        _wait_bound(peer, proc)
        # the greeting was answered with frame 0, possibly re-sent; answer whatever arrives next
        frame = peer.frame()
        times = []
        for _ in range(50):
            assert frame[-1].get_type() == "LOCAL_POSITION_NED"
            times.append(frame[-1].time_boot_ms)
            peer.answer(frame, 0.0)
            frame = peer.frame()
        assert times[-1] - times[0] == 49  # exactly one 1 ms period per answered frame
        assert all(b - a == 1 for a, b in zip(times, times[1:]))
        # no answer: the same frame comes again (a lost datagram recovers)
        again = peer.frame()
        assert again is not None and again[-1].time_boot_ms == frame[-1].time_boot_ms
        # garbage and a NaN command: the simulator stays up and keeps the lockstep going
        peer.send_raw(b"\xfd\x09garbage")
        nan = mavlink.MAVLink_hil_actuator_controls_message(frame[-1].time_boot_ms * 1000, [float("nan")] * 16, 128, 0)
        peer.send_raw(nan.pack(peer.mav))
        nxt = peer.frame()
        assert nxt[-1].time_boot_ms == frame[-1].time_boot_ms + 1
    finally:
        err = _stop(proc)
    assert "non-finite rotor command" in err
    assert "frame sent again" in err


def test_paced_lockstep_with_polling_still_advances_one_period_per_answer():
    """At a finite speed the simulator sleeps before it reads the answer, and --spin polls for it first: still
    exactly one period per answered frame, none without an answer."""
    inst = BASE + 4
    proc = _start(inst, "--speed", "20", "--spin", "300")
    peer = Peer(inst)
    try:
        _wait_bound(peer, proc)
        frame = peer.frame()
        times = []
        for _ in range(40):
            times.append(frame[-1].time_boot_ms)
            peer.answer(frame, 0.0)
            frame = peer.frame()
        assert all(b - a == 1 for a, b in zip(times, times[1:]))
        again = peer.frame()  # not answered: the same frame again, no step
        assert again is not None and again[-1].time_boot_ms == frame[-1].time_boot_ms
    finally:
        _stop(proc)


def test_free_run_advances_without_answers_and_stops_motors_when_commands_stop(tmp_path):
    """Commands flow until the frames read say 1.5 s of simulated time, then stop; the simulator runs on to
    its duration alone, and the motors stop 0.5 s of simulated time after the last command arrived (the time
    it logs, so a loaded machine that reads the frames late moves the moment, not the outcome)."""
    inst = BASE + 1
    log = tmp_path / "truth.csv"
    duration = 4.0
    proc = _start(
        inst,
        "--free-run",
        "--scenario",
        "hover",
        "--truth-log",
        str(log),
        "--truth-rate",
        "50",
        "--duration",
        str(duration),
    )
    peer = Peer(inst)
    try:
        _wait_bound(peer, proc)
        hover = 746.0 / 1200.0
        frame = peer.frame()
        while frame is not None and frame[-1].time_boot_ms < 1500:  # simulated time, as the frames carry it
            peer.answer(frame, hover)
            frame = peer.frame()
        last = frame[-1].time_boot_ms if frame else 0
        while (frame := peer.frame(timeout=2.0)) is not None:  # stop answering; it keeps running
            last = frame[-1].time_boot_ms
        assert proc.wait(timeout=WALL_S) == 0
    finally:
        err = _stop(proc) if proc.poll() is None else proc.stderr.read()
    assert last >= 1000 * duration - 100  # ran to its duration without answers
    stopped = re.search(r"t=([\d.]+) s: no rotor commands for [\d.]+ s, motors stopped", err)
    assert stopped, err
    t_stop = float(stopped.group(1))
    assert 2.0 - 0.05 <= t_stop <= duration - 1.0, err  # >= 0.5 s after the last command, and room to fall
    rows = list(csv.DictReader(open(log)))
    z = {round(float(r["t"]), 2): float(r["z"]) for r in rows}
    # held up by the commands: without them it would be on the ground by 0.64 s (free fall from 2 m); the
    # simulator runs on the wall clock, so a loaded machine whose first answers come late costs some height
    assert abs(z[1.0] - 2.0) < 0.8
    assert z[round(t_stop + 0.9, 1)] < z[round(t_stop, 1)] - 1.0  # falling once the motors stopped


def test_a_taken_port_is_a_clear_error_not_a_traceback():
    inst = BASE + 2
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind(("127.0.0.1", 4560 + inst))
    try:
        run = subprocess.run(
            [sys.executable, "-m", "sitl", "--instance", str(inst)],
            capture_output=True,
            text=True,
            timeout=120,
            env=child_env(),
        )
    finally:
        taken.close()
    assert run.returncode == 1
    assert "cannot start" in run.stderr and "Traceback" not in run.stderr


def test_bind_all_interfaces_listens_there_and_still_answers_on_loopback():
    inst = BASE + 3
    proc = _start(inst, "--bind", "0.0.0.0")
    peer = Peer(inst)
    try:
        _wait_bound(peer, proc)
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:  # taken on every address, not only on 127.0.0.1 (which would leave 127.0.0.2 free)
            probe.bind(("127.0.0.2", 4560 + inst))
            taken = False
        except OSError:
            taken = True
        finally:
            probe.close()
    finally:
        err = _stop(proc)
    assert taken and f"listening on 0.0.0.0:{4560 + inst}" in err
