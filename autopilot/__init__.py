"""The flight controller: `python -m autopilot` (link layer, commander, trajectory, telemetry)."""

from common.build import compiled

compiled()  # before the first compiled module is imported: stale extensions are kept out
