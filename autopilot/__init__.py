"""The flight controller: `python -m autopilot` (link layer, commander, trajectory, telemetry)."""
