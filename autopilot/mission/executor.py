"""Pure mission executor: which target to fly now and when an item is reached.

API:
- ``MissionExecutor(acceptance_radius=1.0, altitude_acceptance=0.8)`` (metres; an item's
  own acceptance radius, NAV_WAYPOINT param2 > 0, wins over the default).
- ``load(items)``: new mission (state NOT_STARTED, current 0);
  ``set_current(seq) -> bool`` (a COMPLETE mission becomes PAUSED: ``start()`` flies on);
  ``start()`` / ``pause()`` when the commander enters or leaves AUTO.MISSION; ``current``,
  ``state`` (MISSION_STATE_*), ``items``.
- ``update(pos, home, now, landed=False) -> Step``: ``pos`` is the vehicle's world ENU
  position about home (m), ``home`` a ``geo.Home``, ``now`` seconds on the autopilot's
  clock, ``landed`` the commander's landed flag (ends LAND and RTL items). ``Step.target``
  says what to fly: ``action`` (GOTO, TAKEOFF, LAND, RTL, HOLD), ENU ``position`` (m),
  ``yaw`` (ENU rad, or None = free), speed limits (m/s, None = parameter default) and the
  item ``seq``; ``Step.messages`` holds MISSION_ITEM_REACHED and MISSION_CURRENT to send.
- ``mission_current(in_mission_mode) -> MISSION_CURRENT``, for the periodic stream.

Rules: a position item is reached inside its horizontal acceptance radius and within
``altitude_acceptance`` of its altitude (TAKEOFF: at or above its altitude less
``altitude_acceptance``), then after its hold time (NAV_WAYPOINT param1, NAV_LOITER_TIME
param1, s). NAV_DELAY holds where the vehicle is for param1 s. DO_CHANGE_SPEED takes
effect at once. LAND and RTL end when ``landed``. Every item but RTL, DO_ items too, is
reported by MISSION_ITEM_REACHED once (no report for RTL, as PX4: MAVSDK counts on it). After the last item the
mission is COMPLETE: the vehicle holds at the last target, or stays landed (action LAND)
when the mission ended with LAND or RTL. A QGC WPL home line at item 0
(``items.is_home_placeholder``) is skipped without a MISSION_ITEM_REACHED. ``autocontinue`` is
ignored (always continue).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from math import hypot, isnan, radians

from pymavlink.dialects.v20 import common as mav

from common.frames import frd_to_euler
from common.geo import Home
from common.mission_items import (
    DO_CHANGE_SPEED,
    NAV_DELAY,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    SPEED_DEFAULT,
    SPEED_NO_CHANGE,
    MissionItem,
    is_home_placeholder,
    item_position,
)

Vec3 = tuple[float, float, float]


class Action(enum.Enum):
    """What the autopilot should do with the target."""

    GOTO = "goto"
    TAKEOFF = "takeoff"
    LAND = "land"
    RTL = "rtl"
    HOLD = "hold"


@dataclass(frozen=True)
class Target:
    """Current mission target: action, ENU position (m), ENU yaw (rad) and speed limits (m/s)."""

    action: Action
    position: Vec3
    yaw: float | None = None
    speed_xy: float | None = None
    speed_up: float | None = None
    speed_down: float | None = None
    seq: int = -1


@dataclass
class Step:
    """Result of one executor update: the target and the messages to send."""

    target: Target
    messages: list = field(default_factory=list)


def _yaw_enu(yaw_ned_deg: float) -> float | None:
    """MAVLink yaw (deg, NED, clockwise from north) to ENU yaw (rad); NaN gives None."""
    if isnan(yaw_ned_deg):
        return None
    return frd_to_euler(0.0, 0.0, radians(yaw_ned_deg))[2]


class MissionExecutor:
    """Walks a mission item by item against the vehicle's position."""

    def __init__(self, acceptance_radius: float = 1.0, altitude_acceptance: float = 0.8) -> None:
        self.acceptance_radius = acceptance_radius
        self.altitude_acceptance = altitude_acceptance
        self.items: tuple[MissionItem, ...] = ()
        self.load([])

    # -- mission management --------------------------------------------------------------
    def load(self, items: list[MissionItem]) -> None:
        """Take a new mission; not started, current at the first flown item."""
        self.items = tuple(items)
        self._first = 1 if items and is_home_placeholder(items[0], len(items)) else 0
        self.current = 0
        self.state = mav.MISSION_STATE_NOT_STARTED if items else mav.MISSION_STATE_NO_MISSION
        self._speeds: dict[str, float | None] = {"xy": None, "up": None, "down": None}
        self._enter_item()
        self._last_target: Target | None = None
        self._hold_pos: Vec3 | None = None
        self._announced = -1

    def set_current(self, seq: int) -> bool:
        """Jump to item seq; False if out of range."""
        if not 0 <= seq < len(self.items):
            return False
        self.current = seq
        if self.state == mav.MISSION_STATE_COMPLETE:
            self.state = mav.MISSION_STATE_PAUSED  # resumable: start() flies on from seq
        self._enter_item()
        return True

    def start(self) -> None:
        """Run (or resume) the mission; a complete mission restarts from its first item."""
        if not self.items:
            return
        if self.state == mav.MISSION_STATE_COMPLETE:
            self.current = 0
            self._enter_item()
        self.state = mav.MISSION_STATE_ACTIVE
        self._hold_pos = None

    @property
    def active(self) -> bool:
        """Whether the mission is being flown (MISSION_STATE_ACTIVE)."""
        return self.state == mav.MISSION_STATE_ACTIVE

    def pause(self) -> None:
        """Suspend an active mission (the commander left AUTO.MISSION)."""
        if self.state == mav.MISSION_STATE_ACTIVE:
            self.state = mav.MISSION_STATE_PAUSED
            self._hold_pos = None

    def mission_current(self, in_mission_mode: bool) -> mav.MAVLink_mission_current_message:
        """MISSION_CURRENT with seq, total, mission_state and mission_mode (1 in mission, 2 suspended)."""
        return mav.MAVLink_mission_current_message(
            self.current, len(self.items), self.state, 1 if in_mission_mode else 2
        )

    # -- stepping ------------------------------------------------------------------------
    def _enter_item(self) -> None:
        """Forget progress on the current item (anchor and reach time)."""
        self._anchor: tuple[float, float] | None = None
        self._started_at = 0.0
        self._entry: Vec3 = (0.0, 0.0, 0.0)
        self._reached_at: float | None = None

    def update(self, pos: Vec3, home: Home, now: float, landed: bool = False) -> Step:
        """Advance on the vehicle's ENU position (m) at time now (s); returns target and messages."""
        if self.state != mav.MISSION_STATE_ACTIVE:
            return Step(self._idle_target(pos))
        step = Step(Target(Action.HOLD, pos))  # replaced below
        self.current = max(self.current, self._first)
        while self.current < len(self.items):
            item = self.items[self.current]
            if self._announced != self.current:
                self._announced = self.current
                step.messages.append(self.mission_current(True))
            target, done = self._item_step(item, pos, home, now, landed)
            if not done:
                step.target = self._last_target = target
                return step
            if item.command != NAV_RETURN_TO_LAUNCH:
                step.messages.append(mav.MAVLink_mission_item_reached_message(item.seq))
            self.current += 1
            self._enter_item()
        self.state = mav.MISSION_STATE_COMPLETE
        self.current = len(self.items) - 1
        self._announced = self.current
        step.messages.append(self.mission_current(True))
        step.target = self._idle_target(pos)
        return step

    def _idle_target(self, pos: Vec3) -> Target:
        """Target when no item is flown: complete, stay landed after LAND / RTL or hold the last
        target; not started or paused, hold where the vehicle was when it stopped."""
        last = self._last_target
        if self.state == mav.MISSION_STATE_COMPLETE and last is not None:
            action = Action.LAND if last.action in (Action.LAND, Action.RTL) else Action.HOLD
            return Target(action, last.position, last.yaw, seq=last.seq)
        if self._hold_pos is None:
            self._hold_pos = pos
        return Target(Action.HOLD, self._hold_pos)

    def _item_step(self, item: MissionItem, pos: Vec3, home: Home, now: float, landed: bool) -> tuple[Target, bool]:
        """Target for the item and whether it is finished."""
        speeds = self._speeds
        if item.command == DO_CHANGE_SPEED:
            key = ("xy", "xy", "up", "down")[int(item.param1)]
            if item.param2 != SPEED_NO_CHANGE:
                speeds[key] = None if item.param2 == SPEED_DEFAULT else item.param2
            return Target(Action.HOLD, pos, seq=item.seq), True
        if item.command == NAV_RETURN_TO_LAUNCH:
            return self._target(Action.RTL, (0.0, 0.0, pos[2]), None, item), landed
        if self._anchor is None:
            self._anchor = (pos[0], pos[1])
            self._started_at = now
            self._entry = self._last_target.position if self._last_target else pos
        if item.command == NAV_DELAY:
            return self._target(Action.HOLD, self._entry, None, item), now - self._started_at >= item.param1
        position = item_position(item, home)
        assert position is not None  # every other command the executor flies has a position
        x, y, z = position
        if isnan(x):
            x, y = self._anchor
        yaw = None if item.command == NAV_LOITER_TIME else _yaw_enu(item.param4)
        if item.command == NAV_LAND:
            return self._target(Action.LAND, (x, y, 0.0), yaw, item), landed
        if item.command == NAV_TAKEOFF:
            target = self._target(Action.TAKEOFF, (x, y, z), yaw, item)
            return target, pos[2] >= z - self.altitude_acceptance
        radius = item.param2 if item.command == NAV_WAYPOINT and item.param2 > 0.0 else self.acceptance_radius
        inside = hypot(pos[0] - x, pos[1] - y) <= radius and abs(pos[2] - z) <= self.altitude_acceptance
        if inside and self._reached_at is None:
            self._reached_at = now
        hold = 0.0 if isnan(item.param1) else item.param1
        done = self._reached_at is not None and now - self._reached_at >= hold
        return self._target(Action.GOTO, (x, y, z), yaw, item), done

    def _target(self, action: Action, position: Vec3, yaw: float | None, item: MissionItem) -> Target:
        """Target with the current speed limits."""
        s = self._speeds
        return Target(action, position, yaw, s["xy"], s["up"], s["down"], item.seq)
