"""Shared helpers for the physics tests."""

from __future__ import annotations

from sitl.physics import Plant, PlantParams

MODELS = ("euler", "rigid")
INTEGRATORS = ("semi-implicit", "rk4", "euler")


def hover_thrust(p: PlantParams) -> float:
    """Thrust that holds quadrotor and load, (M + m) g, N."""
    return (p.M + p.m) * p.g


def run(plant: Plant, seconds: float, thrust: float, torque=(0.0, 0.0, 0.0), each=None) -> None:
    """Step the plant for `seconds` with a constant wrench, calling each(plant) after every step."""
    for _ in range(round(seconds / plant.dt)):
        plant.step_wrench(thrust, torque)
        if each is not None:
            each(plant)
