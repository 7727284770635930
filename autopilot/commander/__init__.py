"""The commander, as PX4 splits it: `commander` (arming, the mode table, the landed state), `prearm` (named
pre-arm failures), `failsafe` (conditions in, the highest-precedence action out), `land_detector`,
`auto_disarm`; the modes' references come from `autopilot.navigator`."""

from autopilot.commander.commander import (
    PARAMS,
    Commander,
    CommanderConfig,
    Motors,
    Output,
    default_config,
)
from autopilot.commander.failsafe import Failsafe, FailsafeAction, FailsafeConfig
from autopilot.commander.prearm import PrearmFailure
from autopilot.status import Landed, Result, Setpoint, Severity, VehicleState

__all__ = [
    "PARAMS",
    "Commander",
    "CommanderConfig",
    "Failsafe",
    "FailsafeAction",
    "FailsafeConfig",
    "Landed",
    "Motors",
    "Output",
    "PrearmFailure",
    "Result",
    "Setpoint",
    "Severity",
    "VehicleState",
    "default_config",
]
