"""Local <-> global positions by a flat-earth (equirectangular) projection about home.

API: ``Home(lat_deg, lon_deg, alt_m)`` (alt AMSL, m), ``DEFAULT_HOME`` (PX4 SITL's
47.397742 N, 8.545594 E, 488 m), ``global_to_local(lat, lon, alt_amsl, home) -> (x, y, z)``
and ``local_to_global(x, y, z, home) -> (lat, lon, alt_amsl)``, with (x, y, z) in world ENU
metres relative to home (x east, y north, z up). This is the only projection in the project:
the autopilot, the mission server and the GCS all call it.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import cos, degrees, radians

EARTH_RADIUS_M = 6378137.0  # WGS-84 equatorial radius, m

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Home:
    """Home position: latitude and longitude in degrees, altitude AMSL in metres."""

    lat_deg: float
    lon_deg: float
    alt_m: float


DEFAULT_HOME = Home(47.397742, 8.545594, 488.0)


def global_to_local(lat_deg: float, lon_deg: float, alt_amsl_m: float, home: Home) -> Vec3:
    """Global position (deg, deg, m AMSL) to world ENU metres relative to home."""
    x = radians(lon_deg - home.lon_deg) * EARTH_RADIUS_M * cos(radians(home.lat_deg))
    y = radians(lat_deg - home.lat_deg) * EARTH_RADIUS_M
    return (x, y, alt_amsl_m - home.alt_m)


def local_to_global(x: float, y: float, z: float, home: Home) -> Vec3:
    """World ENU metres relative to home to global position (deg, deg, m AMSL)."""
    lat = home.lat_deg + degrees(y / EARTH_RADIUS_M)
    lon = home.lon_deg + degrees(x / (EARTH_RADIUS_M * cos(radians(home.lat_deg))))
    return (lat, lon, home.alt_m + z)
