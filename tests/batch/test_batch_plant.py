"""The batched plant gives, vehicle by vehicle, what a single Plant gives (same inputs, 1e-9)."""
from __future__ import annotations

import numpy as np
import pytest

from sitl.physics import ForcePulse, Plant, PlantParams, SwingPulse, Wind
from common.allocation import rotors_from_wrench
from sitl.physics.batch import BatchPlant

PARAMS = [PlantParams(), PlantParams(m=0.2, k=9.0, c=3.5), PlantParams(m=0.0), PlantParams(m=1.0, k=24.0, K0=0.05, K1=0.1)]
WINDS = [None, Wind(mean=(2.0, -1.0, 0.0)), Wind(mean=(0.5, 0.5, 0.0), gust=1.0, seed=3), Wind(gust=2.0, seed=7)]
PULSES = (SwingPulse(start=0.1, duration=0.1, alpha_acc=2.0, beta_acc=-1.0), ForcePulse(0.25, 0.05, (1.0, 0.0, -2.0)))
INITIAL = [dict(pos=(0.0, 0.0, 2.0)), dict(pos=(1.0, -1.0, 3.0), vel=(0.3, 0.0, -0.1), swing=(0.4, -0.2)),
           dict(euler=(0.1, -0.05, 0.7), rates=(0.2, 0.1, -0.3)), dict(swing=(-0.3, 0.6), swing_rates=(1.0, -0.5))]


def wrench(p: PlantParams, k: int, v: int) -> tuple[float, tuple[float, float, float]]:
    """A varying thrust (N) and torque (N m) for step k of vehicle v."""
    return ((p.M + p.m) * p.g * (1.0 + 0.2 * np.sin(0.01 * k + v)),
            (0.02 * np.sin(0.013 * k), -0.015 * np.cos(0.007 * k + v), 0.004 * np.sin(0.02 * k)))


def stacked(initial: list[dict]) -> dict:
    """BatchPlant.reset arguments from one Plant.reset dict per vehicle."""
    keys = {"pos": (0.0,) * 3, "vel": (0.0,) * 3, "euler": (0.0,) * 3, "rates": (0.0,) * 3,
            "swing": (0.0, 0.0), "swing_rates": (0.0, 0.0)}
    return {k: np.array([d.get(k, dflt) for d in initial]).T for k, dflt in keys.items()}


@pytest.mark.parametrize("model, integrator, inputs", [
    ("euler", "euler", "wrench"), ("euler", "semi-implicit", "wrench"), ("euler", "euler", "rotors"),
    ("rigid", "semi-implicit", "rotors"), ("rigid", "euler", "rotors"), ("rigid", "semi-implicit", "wrench"),
])
def test_batch_plant_matches_single_plants(model, integrator, inputs):
    steps = 400
    singles = []
    for p, w, init in zip(PARAMS, WINDS, INITIAL):
        plant = Plant(p, model=model, integrator=integrator, ground=False, wind=w, pulses=PULSES)
        plant.reset(**init)
        singles.append(plant)
    batch = BatchPlant(PARAMS, model=model, integrator=integrator, winds=WINDS, pulses=PULSES)
    batch.reset(**stacked(INITIAL))
    for k in range(steps):
        cmds = [wrench(p, k, v) for v, p in enumerate(PARAMS)]
        if inputs == "wrench":
            for plant, (thrust, torque) in zip(singles, cmds):
                plant.step_wrench(thrust, torque)
            batch.step_wrench(np.array([c[0] for c in cmds]), np.array([c[1] for c in cmds]).T)
        else:
            speeds = [rotors_from_wrench(p.airframe, *c) for p, c in zip(PARAMS, cmds)]
            for plant, w in zip(singles, speeds):
                plant.step_rotors(w)
            batch.step_rotors(np.array(speeds).T)
    assert batch.t == pytest.approx(singles[0].t, abs=1e-12)
    for v, plant in enumerate(singles):
        assert np.max(np.abs(batch.y[:, v] - np.array(plant.y))) < 1e-9
        assert batch.tension[v] == pytest.approx(plant.tension, abs=1e-9)
        assert batch.cable_length[v] == pytest.approx(plant.cable_length, abs=1e-12)
        assert np.allclose(batch.euler[:, v], plant.euler, atol=1e-9, rtol=0)
        assert np.allclose(batch.body_rates[:, v], plant.body_rates, atol=1e-9, rtol=0)
        assert np.allclose(batch.rotor_speeds[:, v], plant.rotor_speeds, atol=1e-9, rtol=0)
        assert np.allclose([e[v] for e in batch.kinetic_energy()], plant.kinetic_energy, atol=1e-9, rtol=0)
        if plant.params.has_load:
            assert np.allclose(batch.swing[:, v], plant.swing, atol=1e-12, rtol=0)
    # the run did something: loads swung, winds and pulses acted, the attitude moved
    assert np.max(np.abs(batch.swing[:, [0, 1, 3]])) > 0.05
    assert np.max(np.abs(batch.euler[0:2])) > 0.01


def test_unsupported_integrator_or_model_is_refused_by_name():
    with pytest.raises(ValueError, match="rk4"):
        BatchPlant([PlantParams()], integrator="rk4")
    with pytest.raises(ValueError, match="attitude model"):
        BatchPlant([PlantParams()], model="quat")


# --- per step: random worlds, states and inputs, every model and integrator (hypothesis) ------

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

N_VEHICLES = 3
SETUPS = [("euler", "euler", "wrench"), ("euler", "semi-implicit", "wrench"), ("euler", "euler", "rotors"),
          ("rigid", "semi-implicit", "rotors"), ("rigid", "euler", "rotors"), ("rigid", "semi-implicit", "wrench")]


def _f(draw, lo: float, hi: float) -> float:
    return draw(st.floats(lo, hi, allow_nan=False))


@st.composite
def world(draw) -> tuple:
    """PlantParams and wind of one vehicle."""
    p = PlantParams(M=_f(draw, 1.0, 3.0), m=draw(st.sampled_from([0.0, 0.05, 0.5, 1.2])), L0=_f(draw, 0.3, 1.0),
                    k=_f(draw, 5.0, 40.0), c=_f(draw, 0.0, 8.0), J_rp=_f(draw, 0.0, 3e-4),
                    tau_motor=_f(draw, 0.005, 0.05), K0=draw(st.sampled_from([0.0, 0.05])), K1=_f(draw, 0.0, 0.2),
                    K2=_f(draw, 0.0, 0.05), quad_K1=_f(draw, 0.0, 0.2), quad_K2=_f(draw, 0.0, 0.1))
    wind = draw(st.sampled_from([None, "mean", "gust"]))
    if wind == "mean":
        return p, Wind(mean=(_f(draw, -3, 3), _f(draw, -3, 3), _f(draw, -1, 1)))
    if wind == "gust":
        return p, Wind(mean=(_f(draw, -3, 3), 0.0, 0.0), gust=_f(draw, 0.1, 2.0), seed=draw(st.integers(0, 99)))
    return p, None


@st.composite
def initial_state(draw, p: PlantParams) -> dict:
    """Plant.reset arguments: pose, rates, swing, a taut or slack cable."""
    v = lambda n, a: tuple(_f(draw, -a, a) for _ in range(n))  # noqa: E731
    return dict(pos=v(3, 3.0), vel=v(3, 2.0), euler=v(3, 0.7), rates=v(3, 2.0), swing=v(2, 0.9),
                swing_rates=v(2, 2.0), cable_length=p.L0 * _f(draw, 0.8, 1.6), cable_rate=_f(draw, -1.0, 1.0))


@pytest.mark.parametrize("model, integrator, inputs", SETUPS)
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_every_step_and_derivative_of_the_batch_plant_equal_the_single_plants(model, integrator, inputs, data):
    """From random states, one step and the state derivative after it equal a Plant's per vehicle (1e-12)."""
    worlds = [data.draw(world()) for _ in range(N_VEHICLES)]
    params = [w[0] for w in worlds]
    inits = [data.draw(initial_state(p)) for p in params]
    t0, dt = _f(data.draw, 0.0, 0.35), data.draw(st.sampled_from([0.001, 0.005]))
    singles = []
    for (p, wind), init in zip(worlds, inits):
        plant = Plant(p, model=model, integrator=integrator, dt=dt, ground=False, wind=wind, pulses=PULSES)
        plant.reset(**init, t=t0)
        singles.append(plant)
    batch = BatchPlant(params, model=model, integrator=integrator, dt=dt, winds=[w[1] for w in worlds],
                       pulses=PULSES)
    batch.reset(**{k: np.array([d[k] for d in inits], dtype=float).T for k in inits[0]}, t=t0)
    for v, plant in enumerate(singles):  # the same start (reset is the batch's own code)
        np.testing.assert_allclose(batch.y[:, v], plant.y, rtol=1e-12, atol=1e-12)
        batch.y[:, v] = plant.y
    cmds = [(p.M + p.m) * p.g * _f(data.draw, 0.0, 2.0) for p in params]
    torques = [(_f(data.draw, -0.3, 0.3), _f(data.draw, -0.3, 0.3), _f(data.draw, -0.05, 0.05)) for _ in params]
    if inputs == "wrench":
        for plant, u, tq in zip(singles, cmds, torques):
            plant.step_wrench(u, tq)
        batch.step_wrench(np.array(cmds), np.array(torques).T)
    else:
        speeds = [[_f(data.draw, -50.0, 1.1 * p.w_max) for _ in range(4)] for p in params]
        for plant, w in zip(singles, speeds):
            plant.step_rotors(w)
        batch.step_rotors(np.array(speeds).T)
    deriv = batch.derivative()
    for v, plant in enumerate(singles):
        np.testing.assert_allclose(batch.y[:, v], plant.y, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(deriv[:, v], plant._dyn.deriv(plant.t, plant.y), rtol=1e-12, atol=1e-12)
