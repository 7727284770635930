"""Parameter protocol handler (vehicle side), a pure state machine.

API: ``ParamServer(store, rate=200.0, burst=20)``.
- ``handle(msg, now) -> list``: answers PARAM_REQUEST_LIST (starts a paced stream of every
  PARAM_VALUE), PARAM_REQUEST_READ (by index, or by name when param_index is -1) and
  PARAM_SET (stores and echoes PARAM_VALUE; a refused value is answered with a warning
  STATUSTEXT and PARAM_VALUE carrying the old value). Unknown names or indices get a
  STATUSTEXT. Other messages, or ones for another system, give ``[]``.
- ``poll(now) -> list``: the next PARAM_VALUEs of a running stream, at most ``rate`` per
  second and ``burst`` per call (``now`` in seconds, explicit clock).

Values travel PX4-style: INT32 bytewise in the float field (``encoding``). PARAM_SET is
decoded by the type it declares: INT types bytewise, REAL32 as a float (an integral float
is accepted for an INT32 parameter).
"""
from __future__ import annotations

from collections import deque

from pymavlink.dialects.v20 import common as mav

from common.link.statustext import statustext

from common.param_encoding import INT_TYPES, REAL32, from_wire, to_wire
from .store import ParamStore


class ParamServer:
    """Answers the MAVLink parameter protocol from a ParamStore."""

    def __init__(self, store: ParamStore, sysid: int = 1, compid: int = 1,
                 rate: float = 200.0, burst: int = 20) -> None:
        self.store = store
        self.sysid, self.compid = sysid, compid
        self.rate, self.burst = rate, burst
        self._queue: deque[int] = deque()
        self._next_at = 0.0

    def value_msg(self, name: str) -> mav.MAVLink_param_value_message:
        """PARAM_VALUE for the parameter's current value."""
        d = self.store.definition(name)
        return mav.MAVLink_param_value_message(
            name.encode(), to_wire(self.store[name], d.type), d.type, len(self.store), self.store.index(name))

    def _for_us(self, msg) -> bool:
        return msg.target_system in (0, self.sysid) and msg.target_component in (0, self.compid)

    def handle(self, msg, now: float) -> list:
        """Messages to send in answer to msg (decoded pymavlink message) at time now (s)."""
        kind = msg.get_type()
        if kind not in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET") or not self._for_us(msg):
            return []
        if kind == "PARAM_REQUEST_LIST":
            self._queue = deque(range(len(self.store)))
            self._next_at = now
            return self.poll(now)
        if kind == "PARAM_REQUEST_READ":
            return self._read(msg)
        return self._set(msg)

    def poll(self, now: float) -> list:
        """Next PARAM_VALUEs of the list stream that are due at time now (s)."""
        out: list = []
        self._next_at = max(self._next_at, now - 1.0 / self.rate)
        while self._queue and self._next_at <= now and len(out) < self.burst:
            out.append(self.value_msg(self.store.name_at(self._queue.popleft())))
            self._next_at += 1.0 / self.rate
        return out

    def _read(self, msg) -> list:
        if msg.param_index >= 0:
            if msg.param_index >= len(self.store):
                return statustext(mav.MAV_SEVERITY_WARNING,
                                  f"Parameter index {msg.param_index} unknown: there are {len(self.store)}")
            return [self.value_msg(self.store.name_at(msg.param_index))]
        if msg.param_id not in self.store:
            return statustext(mav.MAV_SEVERITY_WARNING, f"Parameter {msg.param_id} unknown")
        return [self.value_msg(msg.param_id)]

    def _set(self, msg) -> list:
        name = msg.param_id
        if name not in self.store:
            return statustext(mav.MAV_SEVERITY_WARNING, f"Parameter {name} unknown: not set")
        if msg.param_type not in INT_TYPES and msg.param_type != REAL32:
            why: str | None = f"{name}: MAV_PARAM_TYPE {msg.param_type} not supported"
        else:
            why = self.store.set(name, from_wire(msg.param_value, msg.param_type))
        if why is None:
            return [self.value_msg(name)]
        return [*statustext(mav.MAV_SEVERITY_WARNING, f"Refused: {why}"), self.value_msg(name)]
