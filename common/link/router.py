"""Feeds parsed MAVLink messages to the handlers registered for their type."""

from __future__ import annotations

from typing import Any, Protocol

Message = Any  #: a pymavlink MAVLink_message


class Handler(Protocol):
    """Handles some message types: message in, messages to send back on the same link out."""

    msg_types: tuple[str, ...]  #: pymavlink type names, e.g. ("COMMAND_LONG", "COMMAND_INT")

    def handle(self, msg: Message, now: float) -> list[Message]:
        """React to msg at time now (s, the autopilot's clock); return the replies."""


class Router:
    """Type name -> handlers; a message nobody handles is ignored.

    MAVLink routing: a message with a target_system / target_component (0: broadcast) for another
    system or component is not dispatched (this vehicle has no other components to forward to);
    it is counted in `not_for_us`.
    """

    def __init__(self, sysid: int = 0, compid: int = 0) -> None:
        """sysid, compid: this component's ids (0: accept every target)."""
        self._handlers: dict[str, list[Handler]] = {}
        self.sysid, self.compid = sysid, compid
        self.not_for_us = 0

    def for_us(self, msg: Message) -> bool:
        """Whether msg is addressed to this component, to its system's broadcast, or to everyone."""
        system = getattr(msg, "target_system", 0)
        if system and self.sysid and system != self.sysid:
            return False
        component = getattr(msg, "target_component", 0)
        return not (component and self.compid and component != self.compid)

    def add(self, handler: Handler) -> None:
        """Register handler for each of its msg_types."""
        for name in handler.msg_types:
            self._handlers.setdefault(name, []).append(handler)

    def dispatch(self, msg: Message, now: float) -> list[Message]:
        """Give msg to its handlers (when it is for us); their replies, in order."""
        out: list[Message] = []
        handlers = self._handlers.get(msg.get_type(), ())
        if handlers and not self.for_us(msg):
            self.not_for_us += 1
            return out
        for h in handlers:
            out.extend(h.handle(msg, now))
        return out
