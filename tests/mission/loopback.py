"""In-memory MAVLink link between a client and a vehicle-side protocol core, and a fake clock.

``Loopback(core, clock)`` behaves like a pymavlink connection for the client
(``.mav.send(msg)``, ``.recv_match(blocking=False)``): every message is packed to MAVLink 2
bytes and parsed back, so the cores see real decoded messages with source ids (GCS
255/190, vehicle 1/1). ``drop(msg) -> bool`` loses chosen messages in either direction.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mav


class FakeClock:
    """Explicit clock: call it for the time (s); sleep(dt) advances it."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += dt


def wire(msg, src: tuple[int, int] = (255, 190)):
    """Pack msg as MAVLink 2 from src and parse it back (a decoded message with header)."""
    enc = mav.MAVLink(None, srcSystem=src[0], srcComponent=src[1])
    data = msg.pack(enc)
    dec = mav.MAVLink(None)
    out = dec.parse_buffer(data)
    assert out and len(out) == 1, msg
    return out[0]


class Loopback:
    """Client-side connection whose far end is a vehicle-side core with handle()/poll()."""

    def __init__(self, core, clock: FakeClock, drop: Callable[[object], bool] | None = None) -> None:
        self.core, self.clock = core, clock
        self.drop = drop or (lambda m: False)
        self.inbox: deque = deque()
        self.to_vehicle: list = []
        self.to_gcs: list = []
        self.mav = self

    def send(self, msg) -> None:
        """Client sends msg: decode it and hand it to the core."""
        decoded = wire(msg, (255, 190))
        self.to_vehicle.append(decoded)
        if not self.drop(decoded):
            self._deliver(self.core.handle(decoded, self.clock()))

    def _deliver(self, msgs: list) -> None:
        for m in msgs:
            decoded = wire(m, (1, 1))
            self.to_gcs.append(decoded)
            if not self.drop(decoded):
                self.inbox.append(decoded)

    def recv_match(self, blocking: bool = False):
        """Next message for the client, after letting the core poll."""
        self._deliver(self.core.poll(self.clock()))
        return self.inbox.popleft() if self.inbox else None
