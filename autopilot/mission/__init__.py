"""Missions (pure code): items and their checks, the protocol server, the executor, geo.

Plug-in: ``ex = MissionExecutor(); srv = MissionServer(ex, sysid, compid, home, fence)``;
feed every received message to ``srv.handle(msg, now)`` and call ``srv.poll(now)`` each
loop, sending what they return; in AUTO.MISSION call ``ex.start()`` then
``ex.update(pos_enu, home, now, landed)`` each control step and fly ``step.target``.
"""

from common.geo import DEFAULT_HOME, Home, global_to_local, local_to_global
from common.mission_items import Fence, MissionItem, Refusal, check_item, item_position

from .executor import Action, MissionExecutor, Step, Target
from .protocol import MissionServer

__all__ = [
    "Action",
    "MissionExecutor",
    "Step",
    "Target",
    "DEFAULT_HOME",
    "Home",
    "global_to_local",
    "local_to_global",
    "Fence",
    "MissionItem",
    "Refusal",
    "check_item",
    "item_position",
    "MissionServer",
]
