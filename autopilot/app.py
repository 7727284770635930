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
from typing import Final

from autopilot import home as home_params
from autopilot import telemetry_messages as tm
from autopilot.commander import PARAMS as COMMANDER_PARAMS
from autopilot.commander import Commander, CommanderConfig, Motors, Result, Severity, VehicleState
from autopilot.commander.failsafe import GEOFENCE_PARAMS, FailsafeAction, fence_from_params
from autopilot.commander.prearm import SIM_TIMEOUT_S
from autopilot.commands import Clocks, CommandHandler, command_ack
from autopilot.control import Controller, Measurement, Reference, gain_defaults, make_controller
from autopilot.control.base import Vec3
from autopilot.control_links import control_handlers
from autopilot.gcs_services import SERVICE_IDS, GcsServices
from autopilot.mission import MissionExecutor, MissionServer
from autopilot.mission.fence import FenceZones, rally_points
from autopilot.mission.store import load_mission, save_mission
from autopilot.navigator import mission as mission_params
from autopilot.navigator.mission import MissionConfig
from autopilot.offboard import setpoint_from_local_ned
from autopilot.param_binding import controller_gains, controller_name, register_gains
from autopilot.param_source import names, typed_value
from autopilot.params import ParamServer, ParamStore
from autopilot.telemetry import TelemetryScheduler
from common import allocation
from common.airframe import VehicleModel
from common.link.channel import MavChannel, mavlink
from common.link.sim_link import FrameAssembler, actuator_packet
from common.link.statustext import statustext
from common.modes import Mode

log = logging.getLogger("autopilot")
_COMMANDER = names(COMMANDER_PARAMS)  #: a change rebuilds the commander's configuration
_HOME = names(home_params.PARAMS)
_MISSION = names(mission_params.PARAMS)
_GEOFENCE = names(GEOFENCE_PARAMS)
COMPONENT = 1  #: MAV_COMP_ID_AUTOPILOT1
SIM_SILENT_S = 1.0  #: wall seconds without frames after which heartbeats go out on the wall clock
HEARTBEAT_WALL_S = 1.0  #: at least one HEARTBEAT per this many wall seconds on every link, whatever the frames do
MAX_FRAME_STEP_S = 0.25  #: a frame more than this after the last one (simulated s) is a time fault
REBASE_FRAMES = 20  #: consecutive frames stepping regularly from a new time base before it is adopted
AIRBORNE_HEIGHT_M = 0.5  #: a first frame this high above the ground (world ENU z, m) ...
AIRBORNE_SPEED = 1e-4  #: ... and moving faster (m/s) is a vehicle in flight: taken over in a hold
MAX_POSITION_M: Final = 1e5  #: sensor ranges: |position| (m) ...
MAX_SPEED: Final = 100.0  #: ... |velocity| (m/s) ...
MAX_RATE: Final = 100.0  #: ... |body rate| (rad/s) ...
MAX_ANGLE: Final = 4.0 * math.pi  #: ... |attitude or swing angle| (rad); beyond any of them a frame is a sensor fault


def sensor_fault(pos: Vec3, vel: Vec3, euler: Vec3, rates: Vec3, swing: tuple[float, float] | None) -> str | None:
    """Why a simulator frame's values (a `Measurement`'s: world ENU / body FLU, SI) can't be flown on (not
    finite, out of range), or None."""
    sa, sb = (0.0, 0.0) if swing is None else (swing[0], swing[1])
    if (  # every frame: one comparison per value (NaN fails them all)
        abs(pos[0]) <= MAX_POSITION_M
        and abs(pos[1]) <= MAX_POSITION_M
        and abs(pos[2]) <= MAX_POSITION_M
        and abs(vel[0]) <= MAX_SPEED
        and abs(vel[1]) <= MAX_SPEED
        and abs(vel[2]) <= MAX_SPEED
        and abs(euler[0]) <= MAX_ANGLE
        and abs(euler[1]) <= MAX_ANGLE
        and abs(euler[2]) <= MAX_ANGLE
        and abs(rates[0]) <= MAX_RATE
        and abs(rates[1]) <= MAX_RATE
        and abs(rates[2]) <= MAX_RATE
        and abs(sa) <= MAX_ANGLE
        and abs(sb) <= MAX_ANGLE
    ):
        return None
    for what, values, limit in (
        ("position", pos, MAX_POSITION_M),
        ("velocity", vel, MAX_SPEED),
        ("attitude", euler, MAX_ANGLE),
        ("body rate", rates, MAX_RATE),
        ("swing", (sa, sb), MAX_ANGLE),
    ):
        for v in values:
            if not (math.isfinite(v) and abs(v) <= limit):
                return f"{what} {v:g} not finite or beyond {limit:g}"
    return None


def packable(ch: MavChannel, msgs: list) -> list:
    """The messages that encode (fields in range); each one that does not is dropped and logged."""
    out = []
    for m in msgs:
        try:
            m.pack(ch.mav, force_mavlink1=False)
        except Exception as e:
            log.warning("reply %s dropped: %s: %s", m.get_type(), type(e).__name__, e)
            continue
        out.append(m)
    return out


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

    def __init__(self, ap: Autopilot) -> None:
        self.ap = ap
        self._said: dict[str, float] = {}

    def handle(self, msg, now: float) -> list:
        """Accept or refuse one setpoint; no reply message (refusals go out as STATUSTEXT)."""
        ap = self.ap
        if msg.target_system not in (0, ap.cfg.sysid):
            return []
        yaw_now = ap.meas.euler[2] if ap.meas else 0.0
        try:
            sp = setpoint_from_local_ned(msg, yaw_now, ap.clocks.now, ap.params["COM_OF_STAMP_T"])
        except ValueError as e:
            why, wall = str(e), ap.clocks.wall
            if wall - self._said.get(why, -math.inf) >= 1.0:
                self._said[why] = wall
                ap.commander.reject(Result.DENIED, f"Offboard setpoint refused: {why}")
            return []
        if sp.pos is not None:
            refusal = ap.commander.target_refusal(sp.pos)
            if refusal is not None:
                wall = ap.clocks.wall
                if wall - self._said.get("fence", -math.inf) >= 1.0:
                    self._said["fence"] = wall
                    ap.commander.reject(Result.DENIED, f"Offboard setpoint refused: {refusal}")
                return []
        ap.commander.offboard_setpoint(sp, ap.clocks.wall)
        return []


class GcsHeartbeatHandler:
    """Ground-station HEARTBEATs feed the commander's link-loss failsafe, when authenticated: on a keyed
    link an unsigned HEARTBEAT (which MAVLink lets through) proves nothing about the ground station."""

    msg_types: tuple[str, ...] = ("HEARTBEAT",)

    def __init__(self, ap: Autopilot, channel: MavChannel) -> None:
        """channel: the link whose HEARTBEATs these are (it says whether a datagram was authenticated)."""
        self.ap = ap
        self.channel = channel

    def handle(self, msg, now: float) -> list:
        """Note a GCS heartbeat; no reply."""
        if msg.type == mavlink.MAV_TYPE_GCS and self.channel.sender_trusted:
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

    def __init__(
        self, cfg: AutopilotConfig, sim: MavChannel, gcs: list[MavChannel], controller: Controller | None = None
    ) -> None:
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
        payload = cfg.model.payload
        self.commander.nav.ctx.cable_length = payload.L0 if payload.m > 0.0 else 0.0  # landings set the load down
        self.commander.events.extend(boot_texts)
        self._injected_controller = controller is not None
        self._good_law: dict[str, float] = {}  #: the law's parameters of the last controller that worked
        self.controller = controller or self._boot_controller()
        self._controller_stale = False
        self._candidate: Controller | None = None  #: a law built and checked at a parameter change, flown next frame
        fence = fence_from_params(self.params)
        self.mission_server = MissionServer(self.mission, cfg.sysid, COMPONENT, self.origin, fence)
        self.mission_server.on_store = self._on_mission_store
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
        self._flying = False  #: whether the last frame ran the controller
        self._last_t: float | None = None
        self._last_answer: bytes | None = None
        self._period = 0.001
        self._last_frame_wall = -math.inf
        self._last_wall_heartbeat = -math.inf
        self._last_good_t = 0.0  #: s, simulated time of the last frame with valid values
        self._telemetry_t = 0.0  #: s, the telemetry schedule's clock: simulated time advanced by valid steps only
        self._rebase: tuple[float, int] | None = None  #: (last time, count) of frames stepping from a new time base
        self._fault_said = -math.inf  #: wall time the last frame fault was said
        self.frame_faults = 0  #: simulator frames refused (time jumps, bad values, undecodable)
        self._stray = 0  #: datagrams from strangers counted on the simulator link
        self._bad_said: dict[str, float] = {}  # link name -> wall time the last bad-data warning went out
        self.param_servers: list[tuple[MavChannel, ParamServer]] = []
        offboard = OffboardHandler(self)
        self.services = GcsServices(self)  #: QGC's connect sequence, GNSS, battery, ULog, log protocol, MAVFTP
        for ch in gcs:
            sched = TelemetryScheduler(tm.DEFAULT_RATES)
            commands = CommandHandler(
                self.commander,
                sched,
                lambda: self.origin,
                self.clocks,
                cfg.sysid,
                COMPONENT,
                self.build,
                self.mission_server,
            )
            ch.router.add(commands)
            ch.router.add(offboard)
            for handler in control_handlers(
                self.commander, self.clocks, cfg.sysid, lambda: self.params["MPC_THR_HOVER"]
            ):
                ch.router.add(handler)
            ch.router.add(GcsHeartbeatHandler(self, ch))
            self.services.attach(ch, commands)
            ps = ParamServer(self.params, cfg.sysid, COMPONENT)
            ch.router.add(_WallClocked(ps, PARAM_TYPES, self.clocks, asker=lambda ch=ch: ch.sender))
            ch.router.add(
                _WallClocked(self.mission_server, MISSION_TYPES, self.clocks, lambda ch=ch: self._use_mission_link(ch))
            )
            self.param_servers.append((ch, ps))
            self.links.append((ch, sched))
        if cfg.start_armed:
            self.commander.arm(0.0, force=True)
        self._flush_events()

    # ---------------------------------------------------------------- inputs from the shell
    def on_sim_datagram(self, data: bytes, wall: float) -> None:
        """A datagram from the simulator arrived at wall-clock time wall (s); anything it holds is survived."""
        self.clocks.wall = wall
        sim = self.sim
        try:
            fast = self.assembler.frame(data, sim.tlog is not None) if sim.signer is None else None
            if fast is not None:  # the usual frame, read straight from its bytes
                if sim.tlog is not None:
                    sim.tlog.write(sim.time_us, self.assembler.packets)
                measurements: list[Measurement] | None = None
            else:  # anything else: the generic parser (it counts and logs what it refuses)
                measurements = self.assembler.measurements(sim.parse(data))
        except Exception as e:
            self.assembler = FrameAssembler()
            self._frame_fault(f"undecodable frame ({type(e).__name__}: {e})", wall)
            return
        if fast is not None:
            self._guarded_frame(fast, wall)
        elif measurements is not None:
            for meas in measurements:
                self._guarded_frame(meas, wall)
        if self.commander.events:
            self._flush_events()

    def _guarded_frame(self, meas: Measurement, wall: float) -> None:
        """One frame; a bug must not take the vehicle down: it is said, and the frame answered all the same."""
        try:
            self._frame(meas, wall)
        except Exception as e:
            log.exception("frame at %.3f s", meas.t)
            self.commander.reject(Result.FAILED, f"Frame failed: {type(e).__name__}: {e}")
            self._answer_last(meas.t)

    def _on_mission_store(self, mission_type: int) -> None:
        """A geofence or rally upload (or clear): the commander enforces the one, RTL uses the other."""
        srv = self.mission_server
        if mission_type == mavlink.MAV_MISSION_TYPE_FENCE:
            self.commander.fence_zones = FenceZones.from_items(srv.fence_items, self.origin)
        elif mission_type == mavlink.MAV_MISSION_TYPE_RALLY:
            self.commander.nav.ctx.rally = rally_points(srv.rally_items, self.origin)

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
            self._dispatch(ch, msg, now)
        if self.mission_server.mission is not self._saved_items and self.cfg.mission_file is not None:
            self._saved_items = self.mission_server.mission  # uploaded or cleared: kept for the next start
            try:
                save_mission(Path(self.cfg.mission_file), self._saved_items)
            except (OSError, ValueError) as e:
                self.commander.reject(Result.FAILED, f"Mission not saved: {e}")
        self._flush_events()

    def _dispatch(self, ch: MavChannel, msg, now: float) -> None:
        """Route one message and send its replies; a handler's exception is a NAK and a STATUSTEXT."""
        kind = msg.get_type()
        try:
            replies = ch.router.dispatch(msg, now)
            ch.reply(packable(ch, replies))
        except Exception as e:  # a bug must not take the vehicle down: say it, keep flying
            log.exception("handling %s", kind)
            self.commander.reject(Result.FAILED, f"{kind} failed: {type(e).__name__}: {e}")
            if kind in ("COMMAND_LONG", "COMMAND_INT"):
                try:
                    ch.reply(packable(ch, [command_ack(msg, Result.FAILED)]))
                except Exception:  # the NAK itself can't go: the STATUSTEXT says it
                    log.exception("NAK for %s", kind)

    def tick(self, wall: float) -> None:
        """Called when nothing arrived for a while: heartbeats on the wall clock while the simulator is silent."""
        self.clocks.wall = wall
        try:
            self._tick(wall)
        except Exception as e:  # a bug must not take the vehicle down
            log.exception("tick")
            self.commander.reject(Result.FAILED, f"Tick failed: {type(e).__name__}: {e}")
        self._flush_events()

    def _tick(self, wall: float) -> None:
        cmd = self.commander
        if self.frames and wall - self._last_frame_wall > cmd.config.failsafe.sensor_timeout:
            cmd.sensors(True, self.clocks.now, wall)  # the simulator went silent: land in flight, off on the ground
        silent = wall - self._last_frame_wall >= SIM_SILENT_S
        if wall - self._last_wall_heartbeat >= HEARTBEAT_WALL_S:  # a ground station never goes blind
            self._last_wall_heartbeat = wall
            hb = tm.heartbeat(cmd)
            if silent:
                self.sim.send([hb])
            for ch, _ in self.links:
                ch.send([hb])
        for ch, ps in self.param_servers:
            for asker, msgs in ps.poll_each(wall):
                ch.send_to(packable(ch, msgs), asker if isinstance(asker, tuple) else None)  # the asker's UDP address
        if self._mission_link is not None:
            self._mission_link.send_to(packable(self._mission_link, self.mission_server.poll(wall)), self._mission_peer)
        self.services.poll(wall)
        self._flush_events()

    # ---------------------------------------------------------------- parameters
    def _law_values(self) -> dict[str, float]:
        """QSP_CTRL and the current law's gains, as stored."""
        name = controller_name(self.params)
        return {"QSP_CTRL": self.params["QSP_CTRL"], **{g: self.params[g] for g in gain_defaults(name)}}

    def _make_controller(self) -> Controller:
        """The law the parameters select, checked: it builds and gives a finite command in a level hover
        (ValueError with the reason otherwise)."""
        name = controller_name(self.params)
        try:
            law = make_controller(name, self.cfg.model, controller_gains(self.params, name))
            hover = (0.0, 0.0, 2.0)
            c = law.update(
                Measurement(0.0, hover, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0)),
                Reference(hover),
                0.001,
            )
            law.reset()
        except Exception as e:
            raise ValueError(f"{type(e).__name__}: {e}") from None
        if not all(math.isfinite(v) for v in (c.thrust, *c.torque)):
            raise ValueError("its output is not finite")
        self._good_law = self._law_values()
        return law

    def _boot_controller(self) -> Controller:
        """The law at boot; gains it fails with (a saved file, --param) are refused one by one, defaults used."""
        try:
            return self._make_controller()
        except ValueError as e:
            why = str(e)
        defaults = gain_defaults(controller_name(self.params))
        for name, value in self._law_values().items():
            d = self.params.definition(name)
            if name in defaults and value != typed_value(d, d.default):
                self.params.set(name, d.default)
                self.commander.say(
                    Severity.WARNING,
                    f"Parameter {name} = {value:g} refused: the control law fails with its gains ({why}); default used",
                )
        try:
            return self._make_controller()
        except ValueError as e:
            self.commander.say(
                Severity.CRITICAL, f"Control law {controller_name(self.params)} fails ({e}): the default law flies"
            )
            self.params.set("QSP_CTRL", self.params.definition("QSP_CTRL").default)
            return self._make_controller()

    def _on_param(self, name: str, value: float) -> None:
        """A parameter changed: apply it (a new control law or gain from the next frame, in flight too)."""
        p = self.params
        if name in _COMMANDER:
            self.commander.configure(CommanderConfig.from_params(p))
        if name in _HOME:
            self.origin = home_params.home_from_params(p)
            self.mission_server.home = self.commander.mission_origin = self.origin
            srv = self.mission_server  # the fence zones and rally points are about the origin: again
            srv.store(list(srv.fence_items), mavlink.MAV_MISSION_TYPE_FENCE)
            srv.store(list(srv.rally_items), mavlink.MAV_MISSION_TYPE_RALLY)
        elif name in _MISSION:
            mc = MissionConfig.from_params(p)
            self.mission.acceptance_radius, self.mission.altitude_acceptance = (
                mc.acceptance_radius,
                mc.altitude_acceptance,
            )
        if name in _GEOFENCE:
            self.mission_server.fence = fence_from_params(p)
        elif not self._injected_controller and (name == "QSP_CTRL" or name in gain_defaults(controller_name(p))):
            try:
                self._candidate = self._make_controller()
            except ValueError as e:  # refused: the value that worked is stored again (and answered)
                good = self._good_law.get(name, p.definition(name).default)
                self.commander.reject(
                    Result.DENIED, f"Refused: {name} = {value:g}: the control law fails with it ({e}); kept {good:g}"
                )
                p.set(name, good)
                return
            self._controller_stale = True

    # ---------------------------------------------------------------- the per-frame path
    def _frame_fault(self, why: str, wall: float) -> None:
        """A simulator frame refused: counted, said (at most once per wall second)."""
        self.frame_faults += 1
        if wall - self._fault_said >= 1.0:
            self._fault_said = wall
            self.commander.reject(Result.FAILED, f"Simulator frame refused: {why} ({self.frame_faults} so far)")

    def _answer_last(self, t: float) -> None:
        """Answer a refused frame with the last command (so a lockstep simulator is not stalled by it)."""
        t_us = round(t * 1e6)
        self.sim.time_us = t_us
        self.sim.transport.send(actuator_packet(self.sim, t_us, self._controls, self.commander.armed))

    def _time_ok(self, meas: Measurement, wall: float) -> bool:
        """Whether the frame's time (s) follows the last frame by a plausible step; a new time base (a restarted
        simulator) is adopted once REBASE_FRAMES frames step regularly from it."""
        last, t = self._last_t, meas.t
        if last is None or 0.0 < t - last <= MAX_FRAME_STEP_S:
            self._rebase = None
            return True
        prev = self._rebase
        count = prev[1] + 1 if prev is not None and 0.0 < t - prev[0] <= MAX_FRAME_STEP_S else 1
        self._rebase = (t, count)
        if count < REBASE_FRAMES:
            self._frame_fault(f"time {t:.3f} s after {last:.3f} s (a jump)", wall)
            return False
        self._rebase = None
        cmd = self.commander
        if not cmd.armed or meas.pos[2] <= AIRBORNE_HEIGHT_M:
            cmd.reset()  # a new simulator with the vehicle on the ground: as after a reboot
            cmd.reject(Result.FAILED, f"Simulator restarted (time {t:.3f} s): state reset")
            if self.cfg.start_armed:
                cmd.arm(wall, force=True)
        else:
            cmd.reject(Result.FAILED, f"Simulator time base moved to {t:.3f} s: resynchronised, still flying")
        self.controller.reset()
        self._last_t = None
        return True

    def _take_over_if_airborne(self, meas: Measurement) -> None:
        """A first frame of a vehicle in flight (a restarted autopilot): armed, holding where it is."""
        cmd = self.commander
        if cmd.armed or meas.pos[2] <= AIRBORNE_HEIGHT_M:
            return
        vx, vy, vz = meas.vel
        if math.sqrt(vx * vx + vy * vy + vz * vz) <= AIRBORNE_SPEED:
            return
        cmd.arm(self.clocks.wall, force=True)  # before the frame: in the air, holding its position
        cmd.say(Severity.CRITICAL, f"Vehicle in flight at {meas.pos[2]:.1f} m: taking over in a hold")

    def _frame(self, meas: Measurement, wall: float) -> None:
        t = meas.t
        last = self._last_t
        if last is not None and t == last and self._last_answer is not None:
            self.sim.transport.send(self._last_answer)  # the simulator re-sent an unanswered frame
            return
        if not self._time_ok(meas, wall):
            self._answer_last(t)
            return
        cmd = self.commander
        pos, vel, euler = meas.pos, meas.vel, meas.euler
        why = sensor_fault(pos, vel, euler, meas.rates, meas.swing)
        if why is not None:  # not fed to the law; after COM_SIM_LOSS_T the failsafe lands on the last good state
            self._frame_fault(why, wall)
            good, timeout = self.meas, cmd.config.failsafe.sensor_timeout
            lost = good is None or wall - self._last_frame_wall > timeout or t - self._last_good_t > timeout
            cmd.sensors(lost, self.clocks.now, wall)
            if not lost or good is None:
                if self._last_t is not None:
                    self._last_t = t  # its time was plausible: the next frame steps from it
                self._answer_last(t)
                return
            meas = Measurement(t, good.pos, good.vel, good.euler, good.rates, good.swing)
            pos, vel, euler = good.pos, good.vel, good.euler
        else:
            if self.frames == 0 or self._last_t is None:
                self._take_over_if_airborne(meas)
            self._last_frame_wall, self._last_good_t = wall, t
            cmd.sensors(False, t, wall)
        last = self._last_t
        if last is not None:
            self._period = t - last
            self._telemetry_t += t - last
        self._last_t = t
        self.meas = meas
        self.clocks.now = t
        self.frames += 1
        t_us = round(t * 1e6)
        cmd.on_frame(VehicleState(t, pos, vel, euler), wall)
        out = cmd.update(t, wall)
        if self._controller_stale:  # a fresh law takes over; its estimates start again from zero
            self._controller_stale = False
            self.controller = self._candidate or self._make_controller()
            self._candidate = None
            cmd.say(Severity.INFO, f"Flying with {self.controller.name}")
        if out.motors == Motors.FLY:
            if out.reset_controller:
                self.controller.reset()
            assert out.ref is not None  # the commander gives a reference with FLY
            if cmd.nav.ctx.load_set_down:  # the load rests on the ground: no swing to damp
                meas = Measurement(meas.t, meas.pos, meas.vel, meas.euler, meas.rates, None)
            w = self._rotors(meas, out.ref)
            if w is None:  # not finite: a failsafe (land with the law reset, or terminate)
                action = cmd.controller_fault(t, wall)
                if action == FailsafeAction.LAND and cmd.armed:
                    self.controller.reset()
                    w = self._rotors(meas, out.ref)
                if w is None and cmd.armed:
                    cmd.disarm(force=True)
                    cmd.say(Severity.CRITICAL, "Flight terminated: the control law gives no finite command")
            else:
                cmd.controller_ok()
            self._controls = w if w is not None and cmd.armed else (0.0, 0.0, 0.0, 0.0)
        else:
            if self._flying:  # landed or disarmed: no adaptation on the ground, estimates start afresh
                self.controller.reset()
            self._controls = self._idle if out.motors == Motors.IDLE else (0.0, 0.0, 0.0, 0.0)
        self._flying = out.motors == Motors.FLY and cmd.armed
        self.ref = out.ref if self._flying else None
        sim = self.sim
        sim.time_us = t_us
        answer = actuator_packet(sim, t_us, self._controls, cmd.armed)
        sim.transport.send(answer)
        self._last_answer = answer
        tt = self._telemetry_t
        if tt >= self.services.next_t:
            self.services.step(tt)
        sim_schedule = self.sim_schedule
        if tt >= sim_schedule.next_due and sim_schedule.due(tt):
            sim.send([tm.heartbeat(cmd)])
        built: dict[int, list] | None = None  # this frame's messages by id, shared by the links (the services' apart)
        for ch, sched in self.links:
            if tt < sched.next_due:  # the usual frame: nothing due on this link
                continue
            ids = sched.due(tt)
            if ids:
                if tm.HEARTBEAT in ids:
                    self._last_wall_heartbeat = wall
                ch.time_us = t_us
                msgs: list = []
                if built is None:
                    built = {}
                for i in ids:
                    if i in SERVICE_IDS:  # built for each link (the GNSS draws its noise per fix)
                        msgs.extend(self.build(i))
                        continue
                    got = built.get(i)
                    if got is None:
                        got = built[i] = self.build(i)
                    msgs.extend(got)
                self._stream(ch, msgs)
        if cmd.mission_messages:
            msgs, cmd.mission_messages = cmd.mission_messages, []
            for ch, _ in self.links:
                self._stream(ch, msgs)
        if cmd.events:
            self._flush_events()

    def _stream(self, ch: MavChannel, msgs: list) -> None:
        """Send telemetry on ch as one datagram, each message packed once; if one does not encode (a field out
        of range), the ones that do (`packable`)."""
        if not msgs:
            return
        try:
            data = ch.pack(msgs)
        except Exception:  # packed again one by one: the bad one is dropped and logged
            data = ch.pack(packable(ch, msgs))
        if data:
            ch.transport.send(data)

    def _rotors(self, meas: Measurement, ref: Reference) -> tuple[float, float, float, float] | None:
        """Rotor commands (fractions of w_max) from the law, or None when its output is not finite (or it fails)."""
        try:
            c = self.controller.update(meas, ref, self._period)
        except Exception as e:
            log.warning("control law: %s: %s", type(e).__name__, e)
            return None
        tx, ty, tz = c.torque
        if not math.isfinite(c.thrust + tx + ty + tz):  # a sum is finite only if every term is
            return None
        k = 1.0 / self._w_max
        w = allocation.rotors_from_wrench(self.cfg.model.airframe, c.thrust, c.torque)
        out = (w[0] * k, w[1] * k, w[2] * k, w[3] * k)
        return out if math.isfinite(out[0] + out[1] + out[2] + out[3]) else None

    # ---------------------------------------------------------------- telemetry
    def build(self, msg_id: int) -> list:
        """Messages for one telemetry id now ([] when it can't be built yet)."""
        cmd, meas, origin = self.commander, self.meas, self.origin
        if msg_id == tm.HEARTBEAT:
            return [tm.heartbeat(cmd)]
        if msg_id == tm.SYS_STATUS:
            fresh = self.clocks.wall - self._last_frame_wall <= SIM_TIMEOUT_S
            fence = cmd.config.failsafe.fence_active(cmd.fence_zones)
            prearm_ok, bat = cmd.prearm_check(self.clocks.wall) is None, self.services.sys_status_battery()
            return [tm.sys_status(fresh, prearm_ok, fence, not cmd.fence_breached, bat)]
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
        if msg_id in SERVICE_IDS:
            return self.services.build(msg_id)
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
            self.services.on_text(severity, text)
            for ch, _ in self.links:
                ch.send(msgs)
