"""The ground station: `python -m gcs` and its library (vehicle, commands, missions, parameters, reports).

As every package of ours it imports `common` first: that selects MAVLink 2 for pymavlink before
any pymavlink module is loaded."""

from common.build import compiled

compiled()  # the lower layer's start-up (MAVLINK20, stale compiled modules kept out), as sitl and autopilot
