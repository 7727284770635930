"""What the parameters mean to the autopilot: commander tunables, controller choice and gains."""
from __future__ import annotations

from autopilot.commander import CommanderConfig
from autopilot.control import CONTROLLER_NAMES, gain_defaults, gain_params
from autopilot.params import CONTROLLERS, ParamStore
from autopilot.params.definitions import GEOFENCE_ACTIONS, LINK_LOSS_ACTIONS, OFFBOARD_LOSS_ACTIONS
from autopilot.trajectory import TrajectoryLimits

#: parameters that feed CommanderConfig
COMMANDER_PARAMS = frozenset({
    "MIS_TAKEOFF_ALT", "MPC_XY_VEL_MAX", "MPC_Z_VEL_MAX_UP", "MPC_Z_VEL_MAX_DN", "MPC_TKO_SPEED",
    "MPC_LAND_SPEED", "MPC_ACC_HOR", "MPC_ACC_UP_MAX", "MPC_ACC_DOWN_MAX", "RTL_RETURN_ALT",
    "COM_DISARM_LAND", "COM_OF_LOSS_T", "COM_OBL_ACT", "COM_DL_LOSS_T", "NAV_DLL_ACT",
    "GF_MAX_HOR_DIST", "GF_MAX_VER_DIST", "GF_ACTION",
})
HOME_PARAMS = frozenset({"QSP_HOME_LAT", "QSP_HOME_LON", "QSP_HOME_ALT"})


def commander_config(store: ParamStore) -> CommanderConfig:
    """CommanderConfig from the current parameter values (SI units)."""
    limits = TrajectoryLimits(
        speed_xy=store["MPC_XY_VEL_MAX"],
        speed_up=min(store["MPC_Z_VEL_MAX_UP"], store["MPC_TKO_SPEED"]),
        speed_down=store["MPC_Z_VEL_MAX_DN"],
        acc=min(store["MPC_ACC_HOR"], store["MPC_ACC_UP_MAX"], store["MPC_ACC_DOWN_MAX"]),
    )
    return CommanderConfig(
        takeoff_alt=store["MIS_TAKEOFF_ALT"], rtl_alt=store["RTL_RETURN_ALT"], land_speed=store["MPC_LAND_SPEED"],
        offboard_timeout=store["COM_OF_LOSS_T"],
        offboard_loss_action=OFFBOARD_LOSS_ACTIONS[int(store["COM_OBL_ACT"])],
        gcs_timeout=float(store["COM_DL_LOSS_T"]), gcs_loss_action=LINK_LOSS_ACTIONS[int(store["NAV_DLL_ACT"])],
        fence_xy=store["GF_MAX_HOR_DIST"], fence_z=store["GF_MAX_VER_DIST"],
        fence_action=GEOFENCE_ACTIONS[int(store["GF_ACTION"])],
        disarm_land_delay=store["COM_DISARM_LAND"], limits=limits)


def controller_name(store: ParamStore) -> str:
    """The control law QSP_CTRL selects."""
    return CONTROLLERS[int(store["QSP_CTRL"])]


def register_gains(store: ParamStore) -> None:
    """Register the gains of every control law (defaults from the law), so the parameter list a GCS
    fetched never changes when QSP_CTRL does."""
    for name in CONTROLLER_NAMES:
        for d in gain_params(name):
            if d.name not in store:
                store.register_float(d.name, d.default, d.min, d.max, d.description)


def controller_gains(store: ParamStore, name: str) -> dict[str, float]:
    """Gains of law `name` from the store (registered by register_gains)."""
    return {gain: float(store[gain]) for gain in gain_defaults(name)}
