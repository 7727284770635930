"""Parameter definitions: name (<= 16 chars), MAV_PARAM_TYPE, default, range, meaning.

API: ``ParamDef`` (``check(value) -> str | None`` says why a value is refused),
``INT32`` / ``REAL32``, ``DEFINITIONS`` (the built-in list; PX4 names where PX4 has the
parameter, ``QSP_*`` for ours), ``CONTROLLERS`` (QSP_CTRL value -> name for
``autopilot.control.make_controller``), ``FAILSAFE_ACTIONS`` / ``GEOFENCE_ACTIONS``.
Controller gains are not listed here: the autopilot registers them at start from
``autopilot.control.gain_defaults(name)`` with ``ParamStore.register_float``.
"""
from __future__ import annotations

from common.param_def import NAME_LEN, ParamDef, int_param
from common.param_def import enum_param as _enum
from common.param_def import real_param as _real
from common.param_encoding import INT32, REAL32

CONTROLLERS = {0: "nftsmc", 1: "pid-lqr", 2: "energy", 3: "lsmc"}
OFFBOARD_LOSS_ACTIONS = {0: "land", 1: "hold", 2: "return"}
LINK_LOSS_ACTIONS = {0: "disabled", 1: "hold", 2: "return", 3: "land"}
GEOFENCE_ACTIONS = {0: "none", 1: "warning", 2: "hold", 3: "return", 5: "land"}


DEFINITIONS: tuple[ParamDef, ...] = (
    _enum("QSP_CTRL", 0, CONTROLLERS, "Controller: 0 NFTSMC, 1 PID-LQR, 2 energy-based, 3 linear SMC"),
    ParamDef("QSP_HOME_LAT", INT32, 473977420, -900000000, 900000000, "Home latitude", "degE7"),
    ParamDef("QSP_HOME_LON", INT32, 85455940, -1800000000, 1800000000, "Home longitude", "degE7"),
    _real("QSP_HOME_ALT", 488.0, -500.0, 9000.0, "m", "Home altitude AMSL"),
    _real("MIS_TAKEOFF_ALT", 3.0, 1.0, 50.0, "m", "Takeoff altitude above home (lifts the load off the ground)"),
    _real("MPC_XY_VEL_MAX", 3.0, 0.5, 15.0, "m/s", "Maximum horizontal speed"),
    _real("MPC_XY_CRUISE", 2.0, 0.5, 15.0, "m/s", "Default horizontal speed in missions"),
    _real("MPC_Z_VEL_MAX_UP", 1.5, 0.2, 8.0, "m/s", "Maximum climb speed"),
    _real("MPC_Z_VEL_MAX_DN", 1.0, 0.2, 4.0, "m/s", "Maximum descent speed"),
    _real("MPC_TKO_SPEED", 1.0, 0.2, 5.0, "m/s", "Takeoff climb speed"),
    _real("MPC_LAND_SPEED", 0.5, 0.1, 2.0, "m/s", "Landing descent speed"),
    _real("MPC_ACC_HOR", 2.0, 0.2, 10.0, "m/s^2", "Maximum horizontal acceleration"),
    _real("MPC_ACC_UP_MAX", 2.0, 0.2, 10.0, "m/s^2", "Maximum upward acceleration"),
    _real("MPC_ACC_DOWN_MAX", 1.5, 0.2, 10.0, "m/s^2", "Maximum downward acceleration"),
    _real("NAV_ACC_RAD", 1.0, 0.05, 50.0, "m", "Default waypoint acceptance radius (horizontal)"),
    _real("NAV_MC_ALT_RAD", 0.8, 0.05, 10.0, "m", "Waypoint altitude acceptance"),
    _real("RTL_RETURN_ALT", 5.0, 1.0, 120.0, "m", "Return altitude above home"),
    _real("COM_DISARM_LAND", 2.0, -1.0, 20.0, "s", "Disarm this long after landing (-1: never)"),
    _real("COM_OF_LOSS_T", 1.0, 0.1, 60.0, "s", "Offboard setpoint loss timeout"),
    _enum("COM_OBL_ACT", 1, OFFBOARD_LOSS_ACTIONS, "Offboard loss action: 0 land, 1 hold, 2 return"),
    ParamDef("COM_DL_LOSS_T", INT32, 10, 5, 300, "GCS link (heartbeat) loss timeout", "s"),
    _enum("NAV_DLL_ACT", 0, LINK_LOSS_ACTIONS, "GCS link loss action: 0 disabled, 1 hold, 2 return, 3 land"),
    _real("GF_MAX_HOR_DIST", 500.0, 0.0, 10000.0, "m", "Geofence: horizontal distance from home (0: off)"),
    _real("GF_MAX_VER_DIST", 120.0, 0.0, 10000.0, "m", "Geofence: height above home (0: off)"),
    _enum("GF_ACTION", 2, GEOFENCE_ACTIONS, "Geofence breach action: 0 none, 1 warning, 2 hold, 3 return, 5 land"),
)
