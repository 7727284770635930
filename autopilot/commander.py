"""The commander: arming, modes, takeoff, landing, RTL, offboard and failsafes (pure state machine).

Time comes in as arguments: `now` is the autopilot's clock (simulated time, s) and `wall` a
wall clock (s) for links that run on wall time (GCS, offboard). A wall-time link counts as
lost only when it has been silent for its timeout on *both* clocks, so fast lockstep
(simulated time racing ahead) and slow lockstep (wall time racing ahead) never trip it
spuriously. Positions are world ENU (m), yaw psi (rad).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

from autopilot.control.base import Reference, Vec3
from autopilot.mission import Action
from autopilot.mission.executor import MissionExecutor
from common.geo import Home
from common.modes import Mode
from autopilot.trajectory import TrajectoryGenerator, TrajectoryLimits, wrap_pi


class Result(IntEnum):
    """MAV_RESULT values used in COMMAND_ACK."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4


class Landed(IntEnum):
    """MAV_LANDED_STATE values."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class Severity(IntEnum):
    """MAV_SEVERITY values used in STATUSTEXT."""

    CRITICAL = 2
    WARNING = 4
    NOTICE = 5
    INFO = 6


class Motors(IntEnum):
    """What the motors do this frame."""

    OFF = 0  #: disarmed: stopped
    IDLE = 1  #: armed on the ground: idle speed
    FLY = 2  #: controller output


@dataclass(frozen=True, slots=True)
class CommanderConfig:
    """Tunables (SI units); the names in brackets are the PX4 parameters they stand for."""

    takeoff_alt: float = 2.5  #: m above home when NAV_TAKEOFF gives NaN (MIS_TAKEOFF_ALT)
    min_takeoff_alt: float = 0.5  #: m above home, lower takeoff targets are denied
    rtl_alt: float = 3.0  #: m above home, RTL climbs to this first if lower (RTL_RETURN_ALT)
    land_speed: float = 0.5  #: m/s final descent (MPC_LAND_SPEED)
    offboard_timeout: float = 1.0  #: s of silence on both clocks (COM_OF_LOSS_T)
    offboard_loss_action: str = "hold"  #: "hold", "land" or "return" (COM_OBL_ACT)
    gcs_timeout: float = 10.0  #: s without a GCS HEARTBEAT on both clocks (COM_DL_LOSS_T)
    gcs_loss_action: str = "disabled"  #: "disabled", "hold", "return" or "land" (NAV_DLL_ACT)
    fence_xy: float = 0.0  #: m from home horizontally, 0: off (GF_MAX_HOR_DIST)
    fence_z: float = 0.0  #: m above home, 0: off (GF_MAX_VER_DIST)
    fence_action: str = "hold"  #: "none", "warning", "hold", "return" or "land" (GF_ACTION)
    sim_timeout: float = 0.5  #: s wall, simulator data older than this fails the pre-arm check
    disarm_land_delay: float = 2.0  #: s landed before auto-disarm, < 0: never (COM_DISARM_LAND)
    disarm_preflight: float = 10.0  #: s armed on the ground without taking off (COM_DISARM_PRFLT)
    arm_max_tilt: float = 0.35  #: rad, pre-arm: level enough
    arm_max_speed: float = 0.2  #: m/s, pre-arm: at rest
    land_detect_time: float = 1.0  #: s of no descent with the reference well below
    limits: TrajectoryLimits = field(default_factory=TrajectoryLimits)


@dataclass(frozen=True, slots=True)
class VehicleState:
    """One simulator frame as the commander needs it (world ENU, SI)."""

    t: float  #: s, simulated time
    pos: Vec3  #: m
    vel: Vec3  #: m/s
    euler: Vec3  #: (phi, theta, psi), rad


@dataclass(frozen=True, slots=True)
class Setpoint:
    """An offboard setpoint, world ENU; None fields are not given."""

    pos: Vec3 | None = None  #: m
    vel: Vec3 | None = None  #: m/s
    acc: Vec3 | None = None  #: m/s^2
    yaw: float | None = None  #: rad
    yaw_rate: float | None = None  #: rad/s


@dataclass(slots=True)
class Output:
    """What the commander wants this frame."""

    motors: Motors
    ref: Reference | None = None  #: controller reference when motors == FLY
    reset_controller: bool = False  #: True on the first FLY frame after idle/off


def _finite(*vals: float) -> bool:
    return all(math.isfinite(v) for v in vals)


class Commander:
    """Vehicle state machine; commands return (Result, reason) and queue STATUSTEXT events."""

    def __init__(self, config: CommanderConfig | None = None, mode: Mode = Mode.POSCTL) -> None:
        self._start(config or CommanderConfig(), mode)

    def _start(self, config: CommanderConfig, mode: Mode) -> None:
        """The state of a fresh commander."""
        self.config = config
        self.mode = mode
        self.armed = False
        self.landed = Landed.ON_GROUND
        self.state: VehicleState | None = None
        self.home: Vec3 | None = None
        self.home_on_ground = False
        self.events: list[tuple[Severity, str]] = []
        self.gen = TrajectoryGenerator(self.config.limits)
        self.mission: MissionExecutor | None = None  #: the mission executor, when wired
        self.mission_origin: Home | None = None  #: the point the executor's positions are about
        self.mission_messages: list = []  #: MISSION_CURRENT / MISSION_ITEM_REACHED to send
        self._last_frame_wall = -math.inf
        self._sp: Setpoint | None = None
        self._sp_t = -math.inf  # simulated time of the last setpoint
        self._sp_wall = -math.inf
        self._off_pos: Vec3 | None = None  # offboard position reference when integrating velocity
        self._off_yaw: float | None = None
        self._last_t: float | None = None
        self._motors = Motors.OFF
        self._gen_live = False  # the generator holds the live reference
        self._takeoff_z: float | None = None
        self._takeoff_start_z = 0.0
        self._rtl_phase = ""
        self._landing = False  # final descent (LAND, or the last phase of RTL)
        self._land_since: float | None = None
        self._landed_at: float | None = None
        self._idle_since: float | None = None
        self._hold_pending = False
        self._gcs_t: float | None = None  # last GCS HEARTBEAT, simulated s
        self._gcs_wall = -math.inf  # and wall s
        self._gcs_lost = False
        self._breached = False

    def reset(self) -> None:
        """Forget the vehicle (a restarted simulator): disarmed, on the ground, no home, no setpoint;
        the configuration, the mission and the queued events are kept."""
        keep = (self.mission, self.mission_origin, self.events, self.mission_messages)
        self._start(self.config, Mode.POSCTL)
        self.mission, self.mission_origin, self.events, self.mission_messages = keep

    @property
    def _s(self) -> VehicleState:
        """The last frame's state (asked for only once a frame has arrived)."""
        s = self.state
        assert s is not None, "no simulator frame yet"
        return s

    @property
    def _home(self) -> Vec3:
        """Home (asked for only once it is set: at the first frame)."""
        h = self.home
        assert h is not None, "no home yet"
        return h

    # ---------------------------------------------------------------- inputs
    def on_frame(self, state: VehicleState, wall: float) -> None:
        """A complete simulator frame arrived (at wall-clock time wall, s)."""
        self.state = state
        self._last_frame_wall = wall
        if self.home is None:
            self.home = state.pos

    def now(self) -> float:
        """The autopilot's clock: simulated time of the last frame (s), 0 before the first."""
        return self.state.t if self.state else 0.0

    def say(self, severity: Severity, text: str) -> None:
        """Queue a STATUSTEXT event."""
        self.events.append((severity, text))

    def reject(self, result: Result, text: str) -> tuple[Result, str]:
        """Refuse something: queue text as a WARNING STATUSTEXT and return (result, text)."""
        self.say(Severity.WARNING, text)
        return result, text

    def configure(self, config: CommanderConfig) -> None:
        """Take new tunables (a parameter changed); the trajectory limits apply from the next target."""
        self.config = config
        self.gen.limits = config.limits

    def _set_mode(self, mode: Mode) -> None:
        if mode != self.mode:
            if self.mode == Mode.MISSION and self.mission is not None:
                self.mission.pause()
            self.mode = mode
            self.say(Severity.INFO, f"Mode: {mode.label}")

    def _airborne(self) -> bool:
        return self.armed and self.landed != Landed.ON_GROUND

    # ---------------------------------------------------------------- arming
    def prearm_failure(self, wall: float) -> str | None:
        """Why arming would be denied now, or None if the pre-arm checks pass."""
        s, c = self.state, self.config
        if s is None or wall - self._last_frame_wall > c.sim_timeout:
            return "no fresh simulator data"
        if not _finite(*s.pos, *s.vel, *s.euler):
            return "state not finite"
        if math.hypot(s.euler[0], s.euler[1]) > c.arm_max_tilt:
            return "not level"
        if math.sqrt(sum(v * v for v in s.vel)) > c.arm_max_speed:
            return "not at rest (not on the ground)"
        if self.mode == Mode.OFFBOARD and not self._offboard_fresh(self.now(), wall):
            return "offboard mode without setpoints"
        return None

    def arm(self, wall: float, force: bool = False) -> tuple[Result, str]:
        """ARM_DISARM(1): pre-arm checks unless force; idempotent."""
        if self.armed:
            return Result.ACCEPTED, "already armed"
        if not force:
            why = self.prearm_failure(wall)
            if why:
                return self.reject(Result.DENIED, f"Arming denied: {why}")
        s = self.state
        at_rest = s is not None and math.sqrt(sum(v * v for v in s.vel)) <= self.config.arm_max_speed
        self.armed = True
        self._motors = Motors.OFF
        self._idle_since = None
        self._landed_at = None
        if s is not None and at_rest:
            self.landed = Landed.ON_GROUND
            self.home, self.home_on_ground = s.pos, True
        else:
            self.landed = Landed.IN_AIR
            self._hold_pending = True
            if self.mode in (Mode.TAKEOFF, Mode.LAND, Mode.RTL, Mode.MISSION):
                self._set_mode(Mode.LOITER)
        self.say(Severity.INFO, "Armed" + (" (forced)" if force else ""))
        return Result.ACCEPTED, "armed"

    def disarm(self, force: bool = False) -> tuple[Result, str]:
        """ARM_DISARM(0): denied in the air unless force; idempotent."""
        if not self.armed:
            return Result.ACCEPTED, "already disarmed"
        if self._airborne() and not force:
            return self.reject(Result.DENIED, "Disarming denied: in air")
        self._disarm("Disarmed" + (" (forced)" if force else ""))
        return Result.ACCEPTED, "disarmed"

    def _disarm(self, text: str) -> None:
        self.armed = False
        self._landing = False
        self._takeoff_z = None
        if self.landed != Landed.ON_GROUND:
            self.landed = Landed.ON_GROUND
        self.say(Severity.INFO, text)

    # ---------------------------------------------------------------- modes and commands
    def set_mode(self, mode: Mode, wall: float) -> tuple[Result, str]:
        """DO_SET_MODE; idempotent (re-entering the current mode changes nothing)."""
        if mode == self.mode:
            return Result.ACCEPTED, f"already {mode.label}"
        if mode == Mode.OFFBOARD:
            if not self._offboard_fresh(self.now(), wall):
                return self.reject(Result.TEMPORARILY_REJECTED, "Offboard denied: no setpoint stream")
            self._off_pos, self._off_yaw = None, None
            self._cancel_auto()
            self._set_mode(mode)
            return Result.ACCEPTED, mode.label
        if mode == Mode.MISSION:
            if self.mission is None or not self.mission.items:
                return self.reject(Result.TEMPORARILY_REJECTED, "Mission denied: no mission")
            self._cancel_auto()
            self._set_mode(mode)
            self.mission.start()
            return Result.ACCEPTED, mode.label
        if mode == Mode.TAKEOFF:
            return self.takeoff(None, wall)
        if mode == Mode.LAND:
            return self.land()
        if mode == Mode.RTL:
            return self.rtl()
        self._set_mode(mode)
        self._cancel_auto()
        if self._airborne():
            self._hold_here()
        return Result.ACCEPTED, mode.label

    def takeoff(self, z_target: float | None, wall: float) -> tuple[Result, str]:
        """NAV_TAKEOFF to z_target (m, ENU; None: home + takeoff_alt); from the ground or pending arming."""
        home_z = self.home[2] if self.home else (self.state.pos[2] if self.state else 0.0)
        z = home_z + self.config.takeoff_alt if z_target is None or not math.isfinite(z_target) else z_target
        if z < home_z + self.config.min_takeoff_alt:
            return self.reject(Result.DENIED, f"Takeoff denied: {z - home_z:.1f} m above home is too low")
        if self._airborne() and self.mode != Mode.TAKEOFF:
            z = max(z, self.state.pos[2]) if self.state else z
            self._cancel_auto()
            self._set_mode(Mode.TAKEOFF)
            self._takeoff_z = z
            self._goto((self.gen.target[0], self.gen.target[1], z) if self._gen_live else None, z)
            return Result.ACCEPTED, "takeoff"
        self._takeoff_z = z
        if self.mode == Mode.TAKEOFF and self._gen_live:
            self.gen.set_target((self.gen.target[0], self.gen.target[1], z))
        self._set_mode(Mode.TAKEOFF)
        return Result.ACCEPTED, "takeoff"

    def change_speed(self, kind: int, speed: float) -> tuple[Result, str]:
        """DO_CHANGE_SPEED for the leg being flown: kind 0/1 horizontal, 3 descent; speed m/s (capped at the
        limit), -1 no change, -2 back to the limit. The next target sets its own speed again."""
        if kind not in (0, 1, 3):
            return self.reject(Result.DENIED, f"Change speed: speed type {kind} not supported (0, 1 horizontal, 3 descent)")
        if not (speed == -1.0 or speed == -2.0 or (math.isfinite(speed) and speed > 0)):
            return self.reject(Result.DENIED, f"Change speed: {speed} m/s is not > 0, -1 or -2")
        if speed != -1.0:
            lim = self.gen.limits
            if kind == 3:
                self.gen.speed_down = lim.speed_down if speed == -2.0 else min(speed, lim.speed_down)
            else:
                self.gen.speed_xy = lim.speed_xy if speed == -2.0 else min(speed, lim.speed_xy)
        return Result.ACCEPTED, "change speed"

    def land(self) -> tuple[Result, str]:
        """NAV_LAND at the current horizontal position."""
        if self.mode == Mode.LAND:
            return Result.ACCEPTED, "already landing"
        self._cancel_auto()
        self._set_mode(Mode.LAND)
        if self._airborne():
            self._start_descent()
        return Result.ACCEPTED, "land"

    def rtl(self) -> tuple[Result, str]:
        """NAV_RETURN_TO_LAUNCH: climb to the return altitude, fly home, land."""
        if self.mode == Mode.RTL:
            return Result.ACCEPTED, "already returning"
        if self.home is None:
            return self.reject(Result.TEMPORARILY_REJECTED, "RTL denied: no home position")
        self._cancel_auto()
        self._set_mode(Mode.RTL)
        if self._airborne():
            self._start_return()
        return Result.ACCEPTED, "rtl"

    def _start_return(self) -> None:
        self._rtl_phase = "climb"
        p = self._stop_or_pos()
        self._goto((p[0], p[1], max(p[2], self._home[2] + self.config.rtl_alt)))

    def reposition(self, pos: Vec3, yaw: float | None = None, speed: float | None = None) -> tuple[Result, str]:
        """DO_REPOSITION: fly to pos (m, ENU; NaN components keep the current target) and hold there."""
        if not self._airborne():
            return self.reject(Result.TEMPORARILY_REJECTED, "Reposition denied: not flying")
        if yaw is not None and not math.isfinite(yaw):
            yaw = None
        cur = self.gen.target if self._gen_live else self._stop_or_pos()
        tgt = (pos[0] if math.isfinite(pos[0]) else cur[0], pos[1] if math.isfinite(pos[1]) else cur[1],
               pos[2] if math.isfinite(pos[2]) else cur[2])
        self._cancel_auto()
        self._set_mode(Mode.LOITER)
        self._goto(tgt, yaw=yaw, speed=speed)
        return Result.ACCEPTED, "reposition"

    def offboard_setpoint(self, sp: Setpoint, wall: float) -> None:
        """A valid offboard setpoint arrived (wall-clock time wall, s)."""
        self._sp, self._sp_t, self._sp_wall = sp, self.now(), wall

    def gcs_heartbeat(self, wall: float) -> None:
        """A ground station's HEARTBEAT arrived (wall-clock time wall, s)."""
        self._gcs_t, self._gcs_wall = self.now(), wall
        if self._gcs_lost:
            self._gcs_lost = False
            self.say(Severity.NOTICE, "GCS link regained")

    def _failsafe(self, action: str, why: str) -> None:
        """Run a failsafe action ("hold", "return", "land"; others only warn) with a CRITICAL text."""
        self.say(Severity.CRITICAL, f"Failsafe: {why}, {action}")
        if not self._airborne() or action not in ("hold", "return", "land"):
            return
        if action == "land":
            self.land()
        elif action == "return" and self.home is not None:
            self.rtl()
        else:
            self._cancel_auto()
            self._set_mode(Mode.LOITER)
            self._hold_here()

    @property
    def fence_breached(self) -> bool:
        """Whether the vehicle is outside the geofence (and the breach action ran)."""
        return self._breached

    def _check_link_and_fence(self, now: float, wall: float) -> None:
        c, s = self.config, self.state
        if (c.gcs_loss_action != "disabled" and self._gcs_t is not None and not self._gcs_lost
                and now - self._gcs_t > c.gcs_timeout and wall - self._gcs_wall > c.gcs_timeout):
            self._gcs_lost = True
            self._failsafe(c.gcs_loss_action, "GCS link lost")
        home = self.home
        if home is None or s is None or not self._airborne():
            return
        out = ((c.fence_xy > 0 and math.hypot(s.pos[0] - home[0], s.pos[1] - home[1]) > c.fence_xy)
               or (c.fence_z > 0 and s.pos[2] - home[2] > c.fence_z))
        if out and not self._breached and c.fence_action != "none":
            self._breached = True
            self._failsafe(c.fence_action, "geofence breached")
        elif not out:
            self._breached = False

    def _offboard_fresh(self, now: float, wall: float) -> bool:
        t = self.config.offboard_timeout
        return self._sp is not None and (now - self._sp_t <= t or wall - self._sp_wall <= t)

    # ---------------------------------------------------------------- references
    def _stop_or_pos(self) -> Vec3:
        if self._gen_live:
            return self.gen.stopping_point()
        return self.state.pos if self.state else (0.0, 0.0, 0.0)

    def _ensure_gen(self) -> None:
        """Make the generator the live reference source, starting from the measured state if it wasn't."""
        if not self._gen_live:
            s = self._s
            self.gen.reset(s.pos, s.vel, s.euler[2])
            self._gen_live = True

    def _goto(self, pos: Vec3 | None, z: float | None = None, yaw: float | None = None,
              speed: float | None = None, speed_down: float | None = None) -> None:
        self._ensure_gen()
        if pos is None:
            p = self.gen.stopping_point()
            pos = (p[0], p[1], z if z is not None else p[2])
        self.gen.set_target(pos, yaw=yaw, speed_xy=speed, speed_down=speed_down)

    def _hold_here(self) -> None:
        if self.state is None:
            self._hold_pending = True
            return
        self._ensure_gen()
        self.gen.set_target(self.gen.stopping_point())

    def _start_descent(self) -> None:
        self._landing = True
        self._land_since = None
        self.landed = Landed.LANDING
        p = self._stop_or_pos()
        self._goto((p[0], p[1], p[2] - 1e4), speed_down=self.config.land_speed)

    def _cancel_auto(self) -> None:
        self._takeoff_z = None
        self._rtl_phase = ""
        self._landing = False
        if self.landed == Landed.LANDING:
            self.landed = Landed.IN_AIR

    # ---------------------------------------------------------------- per frame
    def update(self, now: float, wall: float) -> Output:
        """Advance to now (s, simulated) and say what the motors and controller do this frame."""
        dt = 0.0 if self._last_t is None else max(0.0, now - self._last_t)
        self._last_t = now
        out = self._decide(now, wall, dt)
        out.reset_controller = out.motors == Motors.FLY and self._motors != Motors.FLY
        if out.motors != Motors.FLY:
            self._gen_live = False
        self._motors = out.motors
        return out

    def _decide(self, now: float, wall: float, dt: float) -> Output:
        c, s = self.config, self.state
        if self.mode == Mode.OFFBOARD and not self._offboard_fresh(now, wall):
            self._off_pos = None
            self._failsafe(c.offboard_loss_action, "offboard setpoints lost")
            if self.mode == Mode.OFFBOARD:  # on the ground: leave offboard all the same
                self._set_mode(Mode.LOITER)
        if s is not None:
            self._check_link_and_fence(now, wall)
        if not self.armed or s is None:
            return Output(Motors.OFF)
        if self._hold_pending:
            self._hold_pending = False
            if self._airborne():
                self._hold_here()
        if self.mode == Mode.MISSION and self.mission is not None:
            self._mission_step(now)
        if self.landed == Landed.ON_GROUND:
            return self._on_ground(now, wall, dt)
        ref = self._offboard_ref(now, dt) if self.mode == Mode.OFFBOARD else self._auto_ref(dt)
        if self.landed == Landed.TAKEOFF and s.pos[2] - self._takeoff_start_z > 0.3:
            self.landed = Landed.IN_AIR
        if self._detect_landing(now, ref):
            self.landed = Landed.ON_GROUND
            self._landing = False
            self._landed_at = now
            self.say(Severity.INFO, "Landing detected")
            return self._on_ground(now, wall, dt)
        return Output(Motors.FLY, ref)

    def _on_ground(self, now: float, wall: float, dt: float) -> Output:
        c = self.config
        takeoff = self.mode in (Mode.TAKEOFF, Mode.MISSION) and self._takeoff_z is not None
        offboard = self.mode == Mode.OFFBOARD
        if takeoff or offboard:
            self.landed = Landed.TAKEOFF
            self._takeoff_start_z = self._s.pos[2]
            self._idle_since = None
            self._landed_at = None
            if offboard:
                return Output(Motors.FLY, self._offboard_ref(now, dt))
            self._gen_live = False
            z = self._takeoff_z
            assert z is not None  # takeoff holds it
            self._goto((self._s.pos[0], self._s.pos[1], z))
            self.say(Severity.INFO, f"Takeoff to {z - self._home[2]:.1f} m above home")
            return Output(Motors.FLY, self.gen.step(dt))
        if self._landed_at is not None and 0 <= c.disarm_land_delay <= now - self._landed_at:
            self._landed_at = None
            self._disarm("Disarmed: landed")
            return Output(Motors.OFF)
        if self._landed_at is None:
            if self._idle_since is None:
                self._idle_since = now
            elif now - self._idle_since >= c.disarm_preflight:
                self._idle_since = None
                self._disarm(f"Disarmed: no takeoff within {c.disarm_preflight:g} s")
                return Output(Motors.OFF)
        return Output(Motors.IDLE)

    def _auto_ref(self, dt: float) -> Reference:
        """Reference in the generator-driven modes, advancing takeoff and RTL phases."""
        self._ensure_gen()
        ref = self.gen.step(dt)
        if self.mode == Mode.TAKEOFF and self._takeoff_z is not None:
            if self.gen.at_target(0.05) and abs(self._s.pos[2] - self._takeoff_z) < 0.2:
                self._takeoff_z = None
                self.say(Severity.INFO, "Takeoff complete")
                self._set_mode(Mode.LOITER)
                if self.landed == Landed.TAKEOFF:
                    self.landed = Landed.IN_AIR
        elif self._rtl_phase == "climb" and self.gen.at_target(0.1):
            self._rtl_phase = "return"
            self.gen.set_target((self._home[0], self._home[1], self.gen.target[2]))
        elif self._rtl_phase == "return" and self.gen.at_target(0.1):
            self._rtl_phase = "land"
            self._start_descent()
        elif self.mode == Mode.LAND and not self._landing:
            self._start_descent()
        return ref

    def _mission_step(self, now: float) -> None:
        """Ask the mission executor what to fly and steer the generator (or a takeoff) toward it."""
        mission, origin = self.mission, self.mission_origin
        assert mission is not None and origin is not None  # MISSION mode is entered only with both wired
        step = mission.update(self._s.pos, origin, now, self.landed == Landed.ON_GROUND)
        self.mission_messages.extend(step.messages)
        tg = step.target
        if self.landed == Landed.ON_GROUND:
            if tg.action in (Action.GOTO, Action.TAKEOFF) and self._takeoff_z is None:
                self._takeoff_z = max(tg.position[2], self._home[2] + self.config.min_takeoff_alt)
            return
        self._takeoff_z = None
        if tg.action == Action.RTL:
            if not self._rtl_phase:
                self._start_return()
            return
        if tg.action == Action.LAND:
            if not self._landing:
                self._ensure_gen()
                tgt = (tg.position[0], tg.position[1], self.gen.target[2])
                if math.hypot(tgt[0] - self.gen.pos[0], tgt[1] - self.gen.pos[1]) > 0.1:
                    self.gen.set_target(tgt, yaw=tg.yaw, speed_xy=tg.speed_xy)
                else:
                    self._start_descent()
            return
        self._cancel_auto()
        self._ensure_gen()
        self.gen.set_target(tg.position, yaw=tg.yaw, speed_xy=tg.speed_xy, speed_down=tg.speed_down)

    def _offboard_ref(self, now: float, dt: float) -> Reference:
        """The offboard setpoint, extrapolated with its velocity/acceleration since it arrived; yaw slewed."""
        sp, s = self._sp, self._s
        assert sp is not None  # OFFBOARD is entered and kept only with fresh setpoints
        self._gen_live = False
        age = min(max(0.0, now - self._sp_t), self.config.offboard_timeout)
        vel = sp.vel or (0.0, 0.0, 0.0)
        acc = sp.acc or (0.0, 0.0, 0.0)
        if sp.pos is not None:
            p = sp.pos
            pos = (p[0] + vel[0] * age + 0.5 * acc[0] * age * age, p[1] + vel[1] * age + 0.5 * acc[1] * age * age,
                   p[2] + vel[2] * age + 0.5 * acc[2] * age * age)
            self._off_pos = pos
        else:
            base = self._off_pos if self._off_pos is not None else s.pos
            pos = (base[0] + vel[0] * dt, base[1] + vel[1] * dt, base[2] + vel[2] * dt)
            self._off_pos = pos
        yaw0 = self._off_yaw if self._off_yaw is not None else s.euler[2]
        if sp.yaw is not None:  # slewed at the yaw-rate limit: a yaw step would saturate the motors
            step = self.config.limits.yaw_rate * dt
            yaw = wrap_pi(yaw0 + max(-step, min(step, wrap_pi(sp.yaw - yaw0))))
        else:
            yaw = wrap_pi(yaw0 + (sp.yaw_rate or 0.0) * dt)
        self._off_yaw = yaw
        return Reference(pos=pos, vel=vel, acc=acc, yaw=yaw)

    def _detect_landing(self, now: float, ref: Reference) -> bool:
        """Landed: not descending while the reference is well below, for land_detect_time."""
        s, c = self._s, self.config
        near_ground = not self.home_on_ground or s.pos[2] < self._home[2] + 0.5
        if near_ground and abs(s.vel[2]) < 0.1 and ref.pos[2] < s.pos[2] - 0.4:
            if self._land_since is None:
                self._land_since = now
            return now - self._land_since >= c.land_detect_time
        self._land_since = None
        return False
