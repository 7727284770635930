"""Parameters (pure code): the store with persistence, the protocol handler, the declarations' gathering
and their export as PX4 parameter metadata.

Plug-in: ``store = ParamStore(path=state_dir / f"params-{sysid}.json")`` (every built-in declaration);
register the controller gains (``autopilot.param_binding.register_gains(store)``); ``store.load()``
(log the warnings); ``server = ParamServer(store, sysid, compid)``; feed received messages to
``server.handle(msg, now)``, call ``server.poll(now)`` every loop and send what they return;
react to changes with ``store.subscribe(fn)``.
"""

from common.param_def import ParamDef
from common.param_encoding import INT32, REAL32, from_wire, to_wire

from .declarations import all_params
from .protocol import ParamServer
from .store import ParamStore

__all__ = ["INT32", "REAL32", "ParamDef", "ParamServer", "ParamStore", "all_params", "from_wire", "to_wire"]
