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
    """Type name -> handlers; a message nobody handles is ignored."""

    def __init__(self) -> None:
        self._handlers: dict[str, list[Handler]] = {}

    def add(self, handler: Handler) -> None:
        """Register handler for each of its msg_types."""
        for name in handler.msg_types:
            self._handlers.setdefault(name, []).append(handler)

    def dispatch(self, msg: Message, now: float) -> list[Message]:
        """Give msg to its handlers; their replies, in order."""
        out: list[Message] = []
        for h in self._handlers.get(msg.get_type(), ()):
            out.extend(h.handle(msg, now))
        return out
