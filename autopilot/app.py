"""The autopilot core wired together: simulator frames -> commander -> controller -> allocation ->
HIL_ACTUATOR_CONTROLS, plus the ground-station links (commands, offboard, telemetry, STATUSTEXT).

No sockets or clocks of its own: the process shell hands in datagrams with the wall time, and
the autopilot's clock is the simulated time of the frames.
"""
from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

from autopilot import home as home_params
from autopilot.commander import PARAMS as COMMANDER_PARAMS
from autopilot.commander import Commander, CommanderConfig, Motors, Result, Severity, VehicleState
from autopilot.commander.failsafe import GEOFENCE_PARAMS, fence_from_params
from autopilot.commander.prearm import SIM_TIMEOUT_S
from autopilot.commands import Clocks, CommandHandler
from autopilot.ftp import FtpHandler
from autopilot.control import Controller, Measurement, Reference, gain_defaults, make_controller
from common.link.channel import MavChannel, mavlink
from autopilot.mission import MissionExecutor, MissionServer
from common.link.statustext import statustext
from autopilot.mission.store import load_mission, save_mission
from autopilot.offboard import setpoint_from_local_ned
from autopilot.navigator import mission as mission_params
from autopilot.navigator.mission import MissionConfig
from autopilot.param_binding import controller_gains, controller_name, register_gains
from autopilot.param_source import names
from autopilot.params import ParamServer, ParamStore
from common.modes import Mode
from common.link.sim_link import FrameAssembler, actuator_packet
from autopilot.telemetry import TelemetryScheduler
from autopilot import telemetry_messages as tm
from common import allocation
from common.airframe import VehicleModel

log = logging.getLogger("autopilot")
_COMMANDER = names(COMMANDER_PARAMS)  #: a change rebuilds the commander's configuration
_HOME = names(home_params.PARAMS)
_MISSION = names(mission_params.PARAMS)
_GEOFENCE = names(GEOFENCE_PARAMS)
COMPONENT = 1  #: MAV_COMP_ID_AUTOPILOT1
SIM_SILENT_S = 1.0  #: wall seconds without frames after which heartbeats go out on the wall clock


@dataclass(frozen=True, slots=True)
class AutopilotConfig:
    """What a user configures about the autopilot (SI units)."""

    instance: int = 0
    model: VehicleModel = field(default_factory=VehicleModel)  #: the airframe and the payload as declared
    params: dict[str, float] = field(default_factory=dict)  #: parameter values set at boot (over the file)
    param_file: str | None = None  #: where parameters persist (None: not saved)
    mission_file: str | None = None  #: where the mission persists (None: not saved)
    idle: float = 0.1  #: armed-on-the-ground rotor speed, fraction of w_max
    start_armed: bool = False  #: boot armed and holding the first frame's position (airborne scenarios)

    @property
    def sysid(self) -> int:
        """MAVLink system id, 1 + instance."""
        return 1 + self.instance


class OffboardHandler:
    """SET_POSITION_TARGET_LOCAL_NED -> commander setpoints; refusals said once per second (wall)."""

    msg_types: tuple[str, ...] = ("SET_POSITION_TARGET_LOCAL_NED",)

    def __init__(self, ap: "Autopilot") -> None:
        self.ap = ap
        self._said: dict[str, float] = {}

    def handle(self, msg, now: float) -> list:
        """Accept or refuse one setpoint; no reply message (refusals go out as STATUSTEXT)."""
        ap = self.ap
        if msg.target_system not in (0, ap.cfg.sysid):
            return []
        yaw_now = ap.meas.euler[2] if ap.meas else 0.0
        try:
            sp = setpoint_from_local_ned(msg, yaw_now)
        except ValueError as e:
            why, wall = str(e), ap.clocks.wall
            if wall - self._said.get(why, -math.inf) >= 1.0:
                self._said[why] = wall
                ap.commander.reject(Result.DENIED, f"Offboard setpoint refused: {why}")
            return []
        ap.commander.offboard_setpoint(sp, ap.clocks.wall)
        return []


class GcsHeartbeatHandler:
    """Ground-station HEARTBEATs feed the commander's link-loss failsafe."""

    msg_types: tuple[str, ...] = ("HEARTBEAT",)

    def __init__(self, ap: "Autopilot") -> None:
        self.ap = ap

    def handle(self, msg, now: float) -> list:
        """Note a GCS heartbeat; no reply."""
        if msg.type == mavlink.MAV_TYPE_GCS:
            self.ap.commander.gcs_heartbeat(self.ap.clocks.wall)
        return []


class _WallClocked:
    """Routes a protocol server's message types to it with the wall clock (GCS protocols retry on wall time)."""

    def __init__(self, server, msg_types: tuple[str, ...], clocks: Clocks, on_use=None, asker=None) -> None:
        """asker(): who sent the message being handled, for a server that answers each asker apart."""
        self.server, self.msg_types, self.clocks, self.on_use, self.asker = server, msg_types, clocks, on_use, asker

    def handle(self, msg, now: float) -> list:
        """The server's answer at wall time."""
        if self.on_use is not None:
            self.on_use()
        if self.asker is not None:
            return self.server.handle(msg, self.clocks.wall, self.asker())
        return self.server.handle(msg, self.clocks.wall)


PARAM_TYPES = ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET")
MISSION_TYPES = tuple(MissionServer._HANDLERS)  # the message types the mission server answers


class Autopilot:
    """One vehicle's flight stack over one simulator channel and any number of GCS channels."""

    def __init__(self, cfg: AutopilotConfig, sim: MavChannel, gcs: list[MavChannel],
                 controller: Controller | None = None) -> None:
        self.cfg = cfg
        self.sim = sim
        self.clocks = Clocks()
        self.params = ParamStore(path=cfg.param_file)
        boot_texts = [(Severity.WARNING, w) for w in self.params.load()]
        register_gains(self.params)
        for name, value in cfg.params.items():
            why = self.params.set(name, value)
            if why:
                boot_texts.append((Severity.WARNING, f"Parameter not set: {why}"))
        self.origin = home_params.home_from_params(self.params)
        mc = MissionConfig.from_params(self.params)
        self.mission = MissionExecutor(mc.acceptance_radius, mc.altitude_acceptance)
        self.commander = Commander(CommanderConfig.from_params(self.params))
        self.commander.mission, self.commander.mission_origin = self.mission, self.origin
        self.commander.events.extend(boot_texts)
        self._injected_controller = controller is not None
        self.controller = controller or self._make_controller()
        self._controller_stale = False
        fence = fence_from_params(self.params)
        self.mission_server = MissionServer(self.mission, cfg.sysid, COMPONENT, self.origin, fence)
        if cfg.mission_file is not None:
            items, why = load_mission(Path(cfg.mission_file), self.origin, fence)
            self.mission_server.store(items)
            if why:
                self.commander.events.append((Severity.WARNING, why))
        self._saved_items = self.mission_server.mission
        self._mission_link: MavChannel | None = None
        self._mission_peer: tuple[str, int] | None = None  #: the address on _mission_link the exchange is with
        self.params.subscribe(self._on_param)
        self.meas: Measurement | None = None
        self.ref: Reference | None = None  #: what the controller tracked at the last frame (None: not flying)
        self.assembler = FrameAssembler()
        self.sim_schedule = TelemetryScheduler({tm.HEARTBEAT: 1.0})
        self.links: list[tuple[MavChannel, TelemetryScheduler]] = []
        self.frames = 0
        self._w_max = cfg.model.airframe.w_max
        self._idle = (cfg.idle,) * 4
        self._controls = (0.0, 0.0, 0.0, 0.0)
        self._bad_output = False
        self._flying = False  #: whether the last frame ran the controller
        self._last_t: float | None = None
        self._last_answer: bytes | None = None
        self._period = 0.001
        self._last_frame_wall = -math.inf
        self._last_wall_heartbeat = -math.inf
        self._bad_said: dict[str, float] = {}  # link name -> wall time the last bad-data warning went out
        self.param_servers: list[tuple[MavChannel, ParamServer]] = []
        offboard, heartbeat, ftp = OffboardHandler(self), GcsHeartbeatHandler(self), FtpHandler(cfg.sysid)
        for ch in gcs:
            sched = TelemetryScheduler(tm.DEFAULT_RATES)
            ch.router.add(CommandHandler(self.commander, sched, lambda: self.origin, self.clocks, cfg.sysid,
                                         COMPONENT, self.build, self.mission_server))
            ch.router.add(offboard)
            ch.router.add(heartbeat)
            ch.router.add(ftp)
            ps = ParamServer(self.params, cfg.sysid, COMPONENT)
            ch.router.add(_WallClocked(ps, PARAM_TYPES, self.clocks, asker=lambda ch=ch: ch.sender))
            ch.router.add(_WallClocked(self.mission_server, MISSION_TYPES, self.clocks,
                                       lambda ch=ch: self._use_mission_link(ch)))
            self.param_servers.append((ch, ps))
            self.links.append((ch, sched))
        if cfg.start_armed:
            self.commander.arm(0.0, force=True)
        self._flush_events()

    # ---------------------------------------------------------------- inputs from the shell
    def on_sim_datagram(self, data: bytes, wall: float) -> None:
        """A datagram from the simulator arrived at wall-clock time wall (s)."""
        self.clocks.wall = wall
        for meas in self.assembler.measurements(self.sim.parse(data)):
            self._frame(meas, wall)

    def _use_mission_link(self, ch: MavChannel) -> None:
        """The mission exchange is now with ch's current sender (its retries go there)."""
        self._mission_link, self._mission_peer = ch, ch.sender

    def on_gcs_datagram(self, ch: MavChannel, data: bytes, wall: float, addr=None) -> None:
        """A datagram from a ground station / API client at addr (None: unknown, answered on the
        stream) on channel ch arrived at wall time wall (s); replies go back to addr."""
        self.clocks.wall = wall
        now = self.clocks.now
        bad = ch.bad_packets
        msgs = ch.receive_datagram(data, addr, wall)
        if ch.bad_packets > bad and wall - self._bad_said.get(ch.name, -math.inf) >= 5.0:
            self._bad_said[ch.name] = wall
            self.commander.reject(Result.FAILED, f"Bad MAVLink data on the {ch.name} link ({ch.bad_packets} so far)")
        for msg in msgs:
            try:
                replies = ch.router.dispatch(msg, now)
            except Exception as e:  # a bug must not take the vehicle down: say it, keep flying
                log.exception("handling %s", msg.get_type())
                self.commander.reject(Result.FAILED, f"{msg.get_type()} failed: {type(e).__name__}: {e}")
                replies = []
            ch.reply(replies)
        if self.mission_server.mission is not self._saved_items and self.cfg.mission_file is not None:
            self._saved_items = self.mission_server.mission  # uploaded or cleared: kept for the next start
            save_mission(Path(self.cfg.mission_file), self._saved_items)
        self._flush_events()

    def tick(self, wall: float) -> None:
        """Called when nothing arrived for a while: heartbeats on the wall clock while the simulator is silent."""
        self.clocks.wall = wall
        if wall - self._last_frame_wall >= SIM_SILENT_S and wall - self._last_wall_heartbeat >= 1.0:
            self._last_wall_heartbeat = wall
            hb = tm.heartbeat(self.commander)
            self.sim.send([hb])
            for ch, _ in self.links:
                ch.send([hb])
        for ch, ps in self.param_servers:
            for asker, msgs in ps.poll_each(wall):
                ch.send_to(msgs, asker if isinstance(asker, tuple) else None)  # the asker's UDP address
        if self._mission_link is not None:
            self._mission_link.send_to(self.mission_server.poll(wall), self._mission_peer)
        self._flush_events()

    # ---------------------------------------------------------------- parameters
    def _make_controller(self) -> Controller:
        name = controller_name(self.params)
        return make_controller(name, self.cfg.model, controller_gains(self.params, name))

    def _on_param(self, name: str, value: float) -> None:
        """A parameter changed: apply it (a new control law or gain from the next frame, in flight too)."""
        p = self.params
        if name in _COMMANDER:
            self.commander.configure(CommanderConfig.from_params(p))
        if name in _HOME:
            self.origin = home_params.home_from_params(p)
            self.mission_server.home = self.commander.mission_origin = self.origin
        elif name in _MISSION:
            mc = MissionConfig.from_params(p)
            self.mission.acceptance_radius, self.mission.altitude_acceptance = mc.acceptance_radius, mc.altitude_acceptance
        if name in _GEOFENCE:
            self.mission_server.fence = fence_from_params(p)
        elif not self._injected_controller and (name == "QSP_CTRL" or name in gain_defaults(controller_name(p))):
            self._controller_stale = True

    # ---------------------------------------------------------------- the per-frame path
    def _frame(self, meas: Measurement, wall: float) -> None:
        t = meas.t
        last = self._last_t
        if last is not None and t == last and self._last_answer is not None:
            self.sim.transport.send(self._last_answer)  # the simulator re-sent an unanswered frame
            return
        if last is not None and t < last:  # a new simulator: a new vehicle, as after a reboot
            self.commander.reset()
            self.commander.reject(Result.FAILED, f"Simulator time went back to {t:.3f} s: restarted, state reset")
            if self.cfg.start_armed:
                self.commander.arm(wall, force=True)
            self.controller.reset()
            last = None
        if last is not None:
            self._period = t - last
        self._last_t, self._last_frame_wall = t, wall
        self.meas = meas
        self.clocks.now = t
        self.frames += 1
        t_us = round(t * 1e6)
        cmd = self.commander
        cmd.on_frame(VehicleState(t, meas.pos, meas.vel, meas.euler), wall)
        out = cmd.update(t, wall)
        if self._controller_stale:  # a fresh law takes over; its estimates start again from zero
            self._controller_stale = False
            self.controller = self._make_controller()
            cmd.say(Severity.INFO, f"Flying with {self.controller.name}")
        if out.motors == Motors.FLY:
            if out.reset_controller:
                self.controller.reset()
            assert out.ref is not None  # the commander gives a reference with FLY
            c = self.controller.update(meas, out.ref, self._period)
            tx, ty, tz = c.torque
            if math.isfinite(c.thrust + tx + ty + tz):  # a sum is finite only if every term is
                k = 1.0 / self._w_max
                w = allocation.rotors_from_wrench(self.cfg.model.airframe, c.thrust, c.torque)
                self._controls = (w[0] * k, w[1] * k, w[2] * k, w[3] * k)
                self._bad_output = False
            elif not self._bad_output:  # said once per episode, not every frame
                self._bad_output = True
                cmd.reject(Result.FAILED, "Controller output not finite: last command kept")
        else:
            if self._flying:  # landed or disarmed: no adaptation on the ground, estimates start afresh
                self.controller.reset()
            self._controls = self._idle if out.motors == Motors.IDLE else (0.0, 0.0, 0.0, 0.0)
        self._flying = out.motors == Motors.FLY
        self.ref = out.ref if self._flying else None
        sim = self.sim
        sim.time_us = t_us
        answer = actuator_packet(sim, t_us, self._controls, cmd.armed)
        sim.transport.send(answer)
        self._last_answer = answer
        if self.sim_schedule.due(t):
            sim.send([tm.heartbeat(cmd)])
        for ch, sched in self.links:
            ids = sched.due(t)
            if ids:
                ch.time_us = t_us
                ch.send([m for i in ids for m in self.build(i)])
        if cmd.mission_messages:
            msgs, cmd.mission_messages = cmd.mission_messages, []
            for ch, _ in self.links:
                ch.send(msgs)
        if cmd.events:
            self._flush_events()

    # ---------------------------------------------------------------- telemetry
    def build(self, msg_id: int) -> list:
        """Messages for one telemetry id now ([] when it can't be built yet)."""
        cmd, meas, origin = self.commander, self.meas, self.origin
        if msg_id == tm.HEARTBEAT:
            return [tm.heartbeat(cmd)]
        if msg_id == tm.SYS_STATUS:
            fresh = self.clocks.wall - self._last_frame_wall <= SIM_TIMEOUT_S
            fence = cmd.config.failsafe.fence_enabled
            return [tm.sys_status(fresh, cmd.prearm_check(self.clocks.wall) is None, fence, not cmd.fence_breached)]
        if msg_id == tm.EXTENDED_SYS_STATE:
            return [tm.extended_sys_state(cmd.landed)]
        if msg_id == tm.MISSION_CURRENT:
            return [self.mission.mission_current(cmd.mode == Mode.MISSION)]
        if msg_id == tm.AUTOPILOT_VERSION:
            return [tm.autopilot_version(self.cfg.sysid)]
        if msg_id == tm.GPS_GLOBAL_ORIGIN:
            return [tm.gps_global_origin(origin, self.clocks.now)]
        if msg_id == tm.HOME_POSITION:
            return [tm.home_position(cmd.home, origin, self.clocks.now)] if cmd.home else []
        if meas is None:
            return []
        if msg_id == tm.ATTITUDE:
            return [tm.attitude(meas)]
        if msg_id == tm.LOCAL_POSITION_NED:
            return [tm.local_position_ned(meas)]
        if msg_id == tm.GLOBAL_POSITION_INT:
            return [tm.global_position_int(meas, origin, cmd.home[2] if cmd.home else 0.0)]
        if msg_id == tm.NAMED_VALUE_FLOAT:
            return tm.named_values(meas, self.controller.estimates())
        if msg_id == tm.POSITION_TARGET_LOCAL_NED:
            return [tm.position_target_local_ned(meas.t, self.ref)] if self.ref is not None else []
        return []

    def _flush_events(self) -> None:
        """Send queued commander events as STATUSTEXT on every GCS link (and log them)."""
        events, self.commander.events = self.commander.events, []
        for severity, text in events:
            log.log(logging.WARNING if severity <= Severity.WARNING else logging.INFO, "%s", text)
            msgs = statustext(int(severity), text)
            for ch, _ in self.links:
                ch.send(msgs)
