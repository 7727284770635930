"""The modules of `common` that mypyc compiles at install (data only: read by setup.py and common/build.py)."""

COMPILED = (
    "common.frames",
    "common.numeric",
    "common.airframe",
    "common.allocation",
    "common.link.sim_link",
    "common.link.fast_codec",
    "common.link.tlog",
    "common.link.channel",
    "common.link.transport",
)
