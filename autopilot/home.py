"""Home: where the local frame's origin (world ENU 0, 0, 0) is on the globe."""

from __future__ import annotations

from autopilot.param_source import ParamSource
from common.geo import Home
from common.param_def import ParamDef, real_param
from common.param_encoding import INT32

#: latitude and longitude are INT32 degE7: a REAL32 latitude is good to about 0.4 m only
PARAMS: tuple[ParamDef, ...] = (
    ParamDef("QSP_HOME_LAT", INT32, 473977420, -900000000, 900000000, "Home latitude", "degE7"),
    ParamDef("QSP_HOME_LON", INT32, 85455940, -1800000000, 1800000000, "Home longitude", "degE7"),
    real_param("QSP_HOME_ALT", 488.0, -500.0, 9000.0, "m", "Home altitude AMSL"),
)


def home_from_params(p: ParamSource) -> Home:
    """Home from QSP_HOME_LAT / _LON (degE7) and QSP_HOME_ALT (m AMSL)."""
    return Home(p["QSP_HOME_LAT"] * 1e-7, p["QSP_HOME_LON"] * 1e-7, p["QSP_HOME_ALT"])
