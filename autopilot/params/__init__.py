"""Parameters (pure code): definitions, the store with persistence, the protocol handler.

Plug-in: ``store = ParamStore(path=state_dir / f"params-{sysid}.json")``; register the
controller gains with ``store.register_float``; ``store.load()`` (log the warnings);
``server = ParamServer(store, sysid, compid)``; feed received messages to
``server.handle(msg, now)``, call ``server.poll(now)`` every loop and send what they return;
react to changes with ``store.subscribe(fn)``.
"""
from .definitions import CONTROLLERS, DEFINITIONS, ParamDef
from common.param_encoding import INT32, REAL32, from_wire, to_wire
from .protocol import ParamServer
from .store import ParamStore

__all__ = ["CONTROLLERS", "DEFINITIONS", "ParamDef", "INT32", "REAL32", "from_wire", "to_wire",
           "ParamServer", "ParamStore"]
