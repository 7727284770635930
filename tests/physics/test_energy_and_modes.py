"""Energy conservation and dissipation; pendulum and cable-bounce periods."""

from __future__ import annotations

import math

import pytest

from sitl.physics import Plant, PlantParams
from tests.physics.conftest import MODELS, hover_thrust, run


def _free_system(p: PlantParams) -> Plant:
    """A swinging, stretching, tumbling system in free fall (no thrust, no ground)."""
    plant = Plant(p, model="rigid", integrator="rk4", ground=False)
    plant.reset(
        pos=(0.0, 0.0, 50.0),
        rates=(0.3, -0.2, 0.5),
        swing=(0.5, -0.3),
        swing_rates=(1.5, 0.8),
        cable_length=p.L0 + 0.15,
        cable_rate=0.2,
    )
    return plant


def test_energy_is_conserved_without_damping_or_drag_with_rk4() -> None:
    p = PlantParams(c=0.0, K2=0.0, quad_K2=0.0)
    plant = _free_system(p)
    e0 = plant.mechanical_energy
    # relative to the energy of the internal motion (swing, stretch, spin), not to m g z
    internal = plant.kinetic_energy[2] + 0.5 * p.k * (plant.cable_length - p.L0) ** 2
    worst = [0.0]
    stretched = [0.0]

    def check(pl: Plant) -> None:
        worst[0] = max(worst[0], abs(pl.mechanical_energy - e0))
        stretched[0] = max(stretched[0], pl.cable_length - p.L0)

    run(plant, 10.0, 0.0, each=check)
    assert stretched[0] > 0.1  # it really stretched
    assert worst[0] / internal < 1e-6


def test_energy_never_increases_with_damping() -> None:
    p = PlantParams()
    plant = _free_system(p)
    energies = [plant.mechanical_energy]
    run(plant, 10.0, 0.0, each=lambda pl: energies.append(pl.mechanical_energy))
    assert max(b - a for a, b in zip(energies, energies[1:])) <= 1e-9
    assert energies[-1] < energies[0] - 1.0  # and the damper did take energy out


def _zero_crossing_period(samples: list[float], dt: float) -> float:
    """Mean period (s) from upward zero crossings of a sampled signal, linearly interpolated."""
    ups = []
    for i in range(1, len(samples)):
        a, b = samples[i - 1], samples[i]
        if a < 0.0 <= b:
            ups.append((i - 1 + a / (a - b)) * dt)
    return (ups[-1] - ups[0]) / (len(ups) - 1)


@pytest.mark.parametrize("model", MODELS)
def test_small_swing_period_matches_the_pendulum_formula(model: str) -> None:
    p = PlantParams()
    plant = Plant(p, model=model, integrator="rk4", ground=False)
    plant.reset(pos=(0.0, 0.0, 5.0), swing=(0.03, 0.0))
    alphas: list[float] = []
    run(plant, 12.0, hover_thrust(p), each=lambda pl: alphas.append(pl.swing[0]))
    expected = 2 * math.pi * math.sqrt(p.M * p.static_length / (p.g * (p.M + p.m)))
    assert _zero_crossing_period(alphas, plant.dt) == pytest.approx(expected, rel=0.01)


def test_cable_bounce_period_matches_the_two_mass_spring() -> None:
    p = PlantParams(c=0.0, K2=0.0)
    plant = Plant(p, integrator="rk4", ground=False)
    plant.reset(pos=(0.0, 0.0, 5.0), cable_length=p.static_length + 0.02)
    stretch: list[float] = []
    run(plant, 3.0, hover_thrust(p), each=lambda pl: stretch.append(pl.cable_length - p.static_length))
    expected = 2 * math.pi / math.sqrt(p.k * (1 / p.m + 1 / p.M))
    assert _zero_crossing_period(stretch, plant.dt) == pytest.approx(expected, rel=0.01)
