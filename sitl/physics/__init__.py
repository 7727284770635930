"""Physics of the quadrotor, the elastic cable and the point-mass load (pure code, no I/O)."""
from sitl.compiled import compiled

compiled()  # before the first compiled module: stale extensions are kept out
from sitl.physics.disturbances import ForcePulse, SwingPulse, Wind  # noqa: E402
from sitl.physics.params import PlantParams  # noqa: E402
from sitl.physics.plant import Plant  # noqa: E402

__all__ = ["ForcePulse", "Plant", "PlantParams", "SwingPulse", "Wind"]
