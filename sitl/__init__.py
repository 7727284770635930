"""The simulated vehicle: `python -m sitl` (physics, sensors, the simulator link)."""

from common.build import compiled

compiled()  # before the first compiled module is imported: stale extensions are kept out
