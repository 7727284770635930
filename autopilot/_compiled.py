"""The modules of `autopilot` that mypyc compiles at install (data only: read by setup.py and common/build.py)."""

COMPILED = (
    "autopilot.control.base",
    "autopilot.control.gains",
    "autopilot.control.sliding",
    "autopilot.control.observer",
    "autopilot.control.attitude",
    "autopilot.control.sliding_mode",
    "autopilot.control.lqr_attitude",
    "autopilot.control.pid_lqr",
    "autopilot.control.energy",
    "autopilot.trajectory",
    "autopilot.telemetry",
    "autopilot.offboard",
    "autopilot.commander",
    "autopilot.app",
)
