"""The simulator process: SimCore wired to its link (a UDP socket, or zenoh) and the wall clock, lockstep or
free-running; the ground truth to a CSV file and, on zenoh, to `<prefix>/<sysid>/truth`."""

from __future__ import annotations

import gc
import logging
import select
import socket
import struct
import time
from typing import Any, Final

from common.build import build_name
from common.link.endpoint import ZenohEndpoint
from common.link.transport import SpinWait
from sitl.clock import LockstepGate, Pacer
from sitl.core import SimCore
from sitl.options import SimOptions
from sitl.truth_log import TruthLog, truth_json

log = logging.getLogger("sitl")

RESEND_AFTER_S = 0.5  #: lockstep: wall-clock wait for an answer before the frame is sent again
PEER_SILENT_S = 1.0  #: wall seconds the autopilot must be silent before another address is taken as the autopilot
_monotonic: Final = time.monotonic  #: a module constant (Final: compiled, no lookup per datagram)


class SimServer:
    """Owns the socket, the peer address and the optional truth log of one simulator run (UDP link)."""

    def __init__(self, opts: SimOptions) -> None:
        self.opts = opts
        self.core = SimCore(opts)
        self._open_link()
        self.peer: tuple[str, int] | None = None
        self._peer_heard = -1e9  #: wall time (monotonic s) of the autopilot's last valid datagram
        self.strangers = 0  #: datagrams from other addresses ignored while the autopilot talks
        self._gate = LockstepGate(RESEND_AFTER_S)
        self.truth = TruthLog(open(opts.truth_log, "w")) if opts.truth_log else None
        self._truth_every = max(1, round(opts.rate / opts.truth_rate))
        self._steps = 0
        self._wall_start: float | None = None  #: wall clock at the first frame, s
        self._end_us = round(opts.duration * 1e6) if opts.duration is not None else None
        self.truth_pub: Any = None  #: the zenoh publisher of `<prefix>/<sysid>/truth` (None: not published)
        self._pub_every = max(1, round(opts.rate / opts.zenoh_truth_rate)) if opts.zenoh_truth_rate > 0 else 0
        self.truth_published = 0  #: truth samples published
        if opts.zenoh is not None and self._pub_every:
            try:
                self._open_truth(opts.zenoh)
            except Exception as e:  # the simulator flies without it (the CSV log still has the truth)
                log.warning("ground truth not published on zenoh: %s: %s", type(e).__name__, e)

    def _open_link(self) -> None:
        """Bind the UDP socket of the simulator link."""
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((self.opts.bind, self.opts.port))
        self._recvfrom = self.sock.recvfrom  #: bound once: no method lookup per datagram
        self._sendto = self.sock.sendto

    def _open_truth(self, ep: ZenohEndpoint) -> None:
        """Declare the truth publisher on ep's bus (zenoh loads only when used)."""
        from common.link.zenoh_transport import TRUTH, open_session, truth_publisher

        key = ep.key(self.opts.sysid, *TRUTH)
        self.truth_pub = truth_publisher(open_session(ep), key)
        log.info("ground truth on zenoh %s every %d steps", key, self._pub_every)

    def close(self) -> None:
        """Release the socket and the log."""
        self._close_link()
        if self.truth is not None:
            self.truth.close()
        if self.truth_pub is not None:
            try:
                self.truth_pub.undeclare()
            except Exception:
                pass

    def _close_link(self) -> None:
        self.sock.close()

    def _recv(self) -> bool:
        """Read one datagram (blocking per the socket's timeout); True when it held an actuator message."""
        try:
            data, addr = self._recvfrom(4096)
        except ConnectionRefusedError:  # ICMP port unreachable: the autopilot went away; keep waiting
            return False
        return self._take(data, addr)

    def _poll(self, spin_s: float) -> bool | None:
        """Non-blocking reads for up to spin_s wall seconds (at least one): None when nothing came, else
        whether the datagram held an actuator message."""
        recvfrom, flags, clock = self._recvfrom, socket.MSG_DONTWAIT, time.perf_counter
        end = clock() + spin_s
        while True:
            try:
                data, addr = recvfrom(4096, flags)
                return self._take(data, addr)
            except BlockingIOError:
                if clock() >= end:
                    return None
            except ConnectionRefusedError:
                return False

    def _take(self, data: bytes, addr: tuple[str, int]) -> bool:
        """Handle one datagram from addr; True when it held an actuator message from the autopilot."""
        now = _monotonic()
        if self.peer is not None and addr != self.peer and now - self._peer_heard < PEER_SILENT_S:
            self.strangers += 1  # the autopilot is alive: nobody else flies the vehicle
            if self.strangers <= 10 or self.strangers % 1000 == 0:
                log.warning(
                    "datagram from %s:%d ignored: the autopilot is at %s:%d (%d so far)",
                    *addr,
                    *self.peer,
                    self.strangers,
                )
            return False
        got = self.core.receive(data)
        if not self.core.decoded:
            return got
        if addr != self.peer:  # the first autopilot, or a new one after the last went silent
            log.info("autopilot at %s:%d", *addr)
            self.peer = addr
        self._peer_heard = now
        return got

    def wait_for_autopilot(self) -> None:
        """Block until the first datagram from an autopilot arrives (the simulator sends nothing before)."""
        self.sock.settimeout(None)
        log.info("listening on %s:%d (%s), waiting for an autopilot", self.opts.bind, self.opts.port, build_name())
        while self.peer is None:
            self._recv()

    def _send(self, frame: bytes) -> None:
        """Send a frame to the autopilot (none before one has spoken)."""
        peer = self.peer
        if peer is None:
            return
        try:
            self._sendto(frame, peer)
        except ConnectionRefusedError:  # a late ICMP error from an earlier send; the frame is re-sent if needed
            pass

    def _log_truth(self) -> None:
        """Write a truth-log row every truth period, publish the truth every zenoh truth period."""
        if self.truth is not None and self._steps % self._truth_every == 0:
            self.truth.write(self.core.t, self.core.plant, self.core.motors.armed)
        if self.truth_pub is not None and self._steps % self._pub_every == 0:
            self._publish_truth()

    def _publish_truth(self) -> None:
        """Publish the truth now (best effort: a failed put is dropped)."""
        core = self.core
        try:
            self.truth_pub.put(truth_json(core.t, self.opts.sysid, core.plant, core.motors.armed))
            self.truth_published += 1
        except Exception as e:
            log.debug("truth not published: %s", e)

    def summary(self) -> str:
        """One line: simulated time run, wall time since the first frame, speed-up, re-sends, refusals."""
        if self._wall_start is None:
            return "no autopilot was heard"
        wall = time.monotonic() - self._wall_start
        return (
            f"ran {self.core.t:.3f} s of simulated time in {wall:.3f} s wall: {self.core.t / wall:.2f}x real time, "
            f"{self._steps} steps, {self._gate.resends} frames re-sent, {self.core.rejected} inputs refused"
            + (f", {self.truth_published} truth samples on zenoh" if self.truth_pub is not None else "")
        )

    def _done(self) -> bool:
        """True once the requested simulated duration has been run."""
        return self._end_us is not None and self.core.t_us >= self._end_us

    def _answered(self, spin: SpinWait) -> bool:
        """Wait for the pending frame's answer: poll for spin's budget, then block (up to the socket's
        timeout); True when the answer came."""
        core, gate = self.core, self._gate
        budget = spin.budget() if spin.spin_s > 0.0 else 0.0
        if budget > 0.0:
            got = self._poll(budget)
            spin.result(got is not None)
            if got is not None:
                return got and core.answered_us is not None and gate.answer(core.answered_us)
        try:
            return self._recv() and core.answered_us is not None and gate.answer(core.answered_us)
        except BlockingIOError:  # SO_RCVTIMEO expired
            return False

    def _set_answer_timeout(self) -> None:
        """A kernel receive timeout on a blocking socket: one syscall per send and per receive
        (a Python-level timeout would poll() before each of them)."""
        sec, usec = divmod(round(RESEND_AFTER_S * 1e6 / 5), 1_000_000)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, struct.pack("ll", sec, usec))

    def run_lockstep(self) -> None:
        """Advance one period per answered frame, paced by the speed factor; re-send unanswered frames.

        Paced, the simulator sleeps right after sending a frame, until the next period is due, and
        reads the answer after that: the answer has arrived meanwhile, so one wake-up a frame instead
        of two (the same order of events as reading first: the answer is applied before the step)."""
        core, clock = self.core, time.monotonic
        pacer, gate = Pacer(self.opts.speed), self._gate
        spin = SpinWait(self.opts.spin_us * 1e-6)
        self.wait_for_autopilot()
        self._set_answer_timeout()
        pacer.anchor(clock(), core.t)
        self._wall_start = clock()
        frame = core.frame()
        self._log_truth()
        self._send(frame)
        gate.sent(core.t_us, clock())
        paced = pacer.speed is not None
        while True:
            if paced and not self._done():
                wait = pacer.wait(clock(), core.t + core.period_us * 1e-6)
                if wait > 0.0:
                    time.sleep(wait)
            while not self._answered(spin):
                if gate.time_to_resend(clock()) == 0.0:
                    self._send(frame)
                    gate.resent(clock())
                    if gate.resends <= 10 or gate.resends % 100 == 0:
                        log.warning(
                            "t=%.3f s: no answer for %.1f s, frame sent again (%d so far)",
                            core.t,
                            RESEND_AFTER_S,
                            gate.resends,
                        )
            if self._done():
                return
            core.advance()
            self._steps += 1
            self._log_truth()
            frame = core.frame()
            self._send(frame)
            gate.sent(core.t_us, clock())

    def run_free(self) -> None:
        """Step on the wall clock (times the speed factor) with the latest commands, whatever the autopilot does."""
        core, clock = self.core, time.monotonic
        pacer = Pacer(self.opts.speed)
        self.wait_for_autopilot()
        self._set_nonblocking()
        pacer.anchor(clock(), core.t)
        self._wall_start = clock()
        self._log_truth()
        self._send(core.frame())
        while not self._done():
            wait = pacer.wait(clock(), core.t + core.period_us * 1e-6)
            while wait > 0.0:
                self._read_for(wait)
                wait = pacer.wait(clock(), core.t + core.period_us * 1e-6)
            core.advance()
            self._steps += 1
            self._log_truth()
            self._send(core.frame())

    def _set_nonblocking(self) -> None:
        self.sock.setblocking(False)

    def _read_for(self, wait: float) -> None:
        """Free run: handle every datagram that arrives within wait wall seconds (returns at the first batch)."""
        if select.select((self.sock,), (), (), wait)[0]:
            try:
                while True:
                    self._recv()
            except BlockingIOError:
                pass


class ZenohSimServer(SimServer):
    """The simulator with its link on zenoh (`ZenohSimLink`, keys `<prefix>/<sysid>/sim/sensors` and
    `.../sim/actuators`): a blocking wait on the link's inbox instead of the socket's receive timeout."""

    def _open_link(self) -> None:
        from common.link.zenoh_transport import ZenohSimLink

        ep = self.opts.link
        assert ep is not None
        self.link = ZenohSimLink(ep, self.opts.sysid, "simulator")
        self._wait_s: float | None = None  #: how long one wait for a sample lasts (None: for ever)

    def _close_link(self) -> None:
        self.link.close()

    def _recv(self) -> bool:
        """Wait for one sample (up to the wait timeout); True when it held an actuator message."""
        data = self.link.wait(self._wait_s)
        if data is None:
            raise BlockingIOError  # as a socket whose receive timeout expired
        return self._take(data, ZENOH_PEER)

    def wait_for_autopilot(self) -> None:
        """Block until the first sample from an autopilot arrives (the simulator sends nothing before)."""
        self._wait_s = None
        log.info("listening on zenoh %s (%s), waiting for an autopilot", self.link.in_key, build_name())
        while self.peer is None:
            try:
                self._recv()
            except BlockingIOError:
                pass

    def _send(self, frame: bytes) -> None:
        """Publish a frame to the autopilot (none before one has spoken)."""
        if self.peer is not None:
            self.link.send(frame)

    def _set_answer_timeout(self) -> None:
        self._wait_s = RESEND_AFTER_S / 5

    def _answered(self, spin: SpinWait) -> bool:
        """Wait for the pending frame's answer (up to the wait timeout); True when it came."""
        core = self.core
        try:
            return self._recv() and core.answered_us is not None and self._gate.answer(core.answered_us)
        except BlockingIOError:
            return False

    def _set_nonblocking(self) -> None:
        self._wait_s = 0.0

    def _read_for(self, wait: float) -> None:
        link = self.link
        data = link.wait(wait)
        while data is not None:
            self._take(data, ZENOH_PEER)
            data = link.wait(0.0)


ZENOH_PEER = ("zenoh", 0)  #: the autopilot's address on a zenoh link (there is one other end)


def serve(opts: SimOptions) -> int:
    """Run the simulator until the duration ends or it is interrupted; returns the exit code."""
    try:
        server = SimServer(opts) if opts.link is None else ZenohSimServer(opts)
    except OSError as exc:
        log.error("cannot start: %s (UDP %s:%d taken by another simulator? use --instance)", exc, opts.bind, opts.port)
        return 1
    except Exception as exc:  # a zenoh session that cannot open (a bad endpoint, ...)
        log.error("cannot start: %s: %s", type(exc).__name__, exc)
        return 1
    gc.collect()
    gc.freeze()  # what start-up made lives as long as the process: no collection walks it again
    try:
        (server.run_free if opts.free_run else server.run_lockstep)()
        log.info("duration reached: %s", server.summary())
    except KeyboardInterrupt:
        log.info("interrupted: %s", server.summary())
    finally:
        server.close()
    return 0
