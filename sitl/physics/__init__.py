"""Physics of the quadrotor, the elastic cable and the point-mass load (pure code, no I/O)."""

from sitl.physics.disturbances import ForcePulse, SwingPulse, Wind
from sitl.physics.params import PlantParams
from sitl.physics.plant import Plant

__all__ = ["ForcePulse", "Plant", "PlantParams", "SwingPulse", "Wind"]
