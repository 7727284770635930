"""Metrics on synthetic traces with known answers, and the scenario definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from qspse.metrics import (
    adjusting_time,
    hold_error_m,
    max_swing_deg,
    overshoot,
    phase_lag_s,
)
from qspse.scenarios import SCENARIOS, scenario, spiral
from qspse.simulate import COLUMNS, Trace, make_plant
from sitl.core import SimCore
from sitl.options import SimOptions
from sitl.scenario import STARTS


def synthetic(key: str, **cols) -> Trace:
    """A Trace of scenario `key` whose named columns are given and all others zero."""
    t = np.arange(0.0, 15.0 + 1e-9, 0.001)
    data = np.zeros((t.size, len(COLUMNS)))
    data[:, 0] = t
    for name, f in cols.items():
        data[:, COLUMNS.index(name)] = f(t)
    return Trace(scenario(key), "test", data)


def test_overshoot_is_the_excursion_beyond_a_moved_to_target():
    tr = synthetic("1", x=lambda t: 2.0 + 0.1 * np.exp(-((t - 3.0) ** 2)) * (t > 1.0) - 2.0 * np.exp(-3 * t))
    assert overshoot(tr, "x") == pytest.approx(0.1, abs=2e-3)


def test_hold_error_is_the_largest_distance_late_and_none_without_late_samples():
    tr = synthetic("1", x=lambda t: 0.3 * (t > 12.0), x_ref=lambda t: 0.0 * t)
    assert hold_error_m(tr, since=10.0) == pytest.approx(0.3)
    short = Trace(tr.scenario, "test", tr.data[tr["t"] < 9.0])
    assert hold_error_m(short, since=10.0) is None


def test_overshoot_when_holding_is_the_largest_deviation():
    tr = synthetic("2", y=lambda t: -0.3 * np.sin(t) * np.exp(-t / 3))
    assert overshoot(tr, "y") == pytest.approx(np.max(0.3 * np.abs(np.sin(tr["t"]) * np.exp(-tr["t"] / 3))))


def test_max_swing_after_release_skips_the_initial_angle():
    tr = synthetic("2", alpha=lambda t: math.pi / 4 * np.cos(3 * t) * np.exp(-t))
    expected = np.degrees(np.max(np.abs(tr["alpha"][tr["t"] > math.pi / 6])))
    assert max_swing_deg(tr, "alpha") == pytest.approx(expected, rel=1e-3)
    assert max_swing_deg(tr, "alpha") < 45.0 * math.exp(-0.5)


def test_adjusting_time_is_the_last_crossing_of_the_energy_threshold():
    tr = synthetic("1", ke_quad=lambda t: np.exp(-t))  # crosses 1e-3 J at ln(1000) s
    assert adjusting_time(tr, "ke_quad") == pytest.approx(math.log(1000.0), abs=2e-3)
    never = synthetic("1", ke_quad=lambda t: 1.0 + 0.0 * t)
    assert adjusting_time(never, "ke_quad") is None


def test_phase_lag_recovers_a_known_delay():
    tr = synthetic("3", x=lambda t: 2 * np.sin(t - 0.3) + 0.01 * t, x_ref=lambda t: 2 * np.sin(t))
    assert phase_lag_s(tr, "x") == pytest.approx(0.3, abs=1e-3)
    assert phase_lag_s(synthetic("1"), "x") is None


def test_scenarios_are_the_papers():
    assert set(SCENARIOS) == {"1", "2", "2p", "3", "noload"}
    for sc in SCENARIOS.values():
        assert sc.duration == 15.0 and sc.dt == 0.001
    assert scenario("1").reference(7.0).pos == (2.0, 2.0, 2.0)
    assert scenario(2).initial["swing"] == (math.pi / 4, math.pi / 4)
    pulse = scenario("2p").pulses[0]
    assert (pulse.start, pulse.duration, pulse.alpha_acc, pulse.beta_acc) == (5.0, 1.0, 2.0, 2.0)
    assert not scenario("noload").params.has_load
    with pytest.raises(ValueError):
        scenario("4")


def test_spiral_derivatives_are_consistent():
    h = 1e-5
    for t in (0.0, 1.3, 7.0):
        a, b = spiral(t), spiral(t + h)
        for i in range(3):
            assert (b.pos[i] - a.pos[i]) / h == pytest.approx(a.vel[i], abs=1e-4)
            assert (b.vel[i] - a.vel[i]) / h == pytest.approx(a.acc[i], abs=1e-4)


@pytest.mark.parametrize("key, start", [("1", "case1"), ("2", "case2"), ("2p", "case2p"), ("3", "case3")])
def test_in_process_cases_start_where_the_simulator_process_starts(key, start):
    """qspse case N and python -m sitl --scenario caseN: the same initial state and the same swing pulses."""
    sim = SimCore(SimOptions(scenario=start)).plant
    mine = make_plant(scenario(key), "rigid")
    assert mine.y == pytest.approx(sim.y, abs=1e-12)
    assert scenario(key).pulses == STARTS[start].swing_pulses
