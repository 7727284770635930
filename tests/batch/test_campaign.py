"""Campaigns: the batched path gives the single-run path's figures (1e-9) on the same draws
(through run_campaign, whose workers run numpy without its AVX-512 loops);
draws are seeded and cover the grid; the runner splits work over processes without changing results."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from qspse.campaign import Axis, Campaign, draws, fly_batch, fly_single, run_campaign

TOL = 1e-9


def assert_same_figures(batch_row: dict, single_row: dict) -> None:
    """Every figure equal within TOL; None (not applicable) exactly where the single path has None."""
    assert batch_row.keys() == single_row.keys()
    for key, want in single_row.items():
        got = batch_row[key]
        if want is None or isinstance(want, str):
            assert got == want, key
        else:
            assert got == pytest.approx(want, abs=TOL, rel=0), key


@pytest.mark.parametrize(
    "case, duration, controllers",
    [
        ("1", 10.2, ("nftsmc",)),  # past 10 s, so the hold error is defined
        ("2", 4.0, ("nftsmc",)),  # release from 45 deg: swing judged after the first zero crossing
        ("3", 8.0, ("nftsmc",)),  # spiral, the most sensitive flight: phase lag over [5, 8] s
        ("noload", 3.0, ("lsmc",)),
        ("2p", 7.0, ("pid-lqr", "energy")),  # the swing pulse at 5-6 s; the baselines
    ],
)
def test_batch_figures_equal_single_run_path(case, duration, controllers):
    c = Campaign(
        case=case,
        runs=2 * len(controllers),
        duration=duration,
        seed=5,
        controller=Axis(levels=controllers),
        swing_deg=Axis(low=0.0, high=20.0),
    )
    if case == "noload":
        c = Campaign(
            case=case, runs=2, duration=duration, controller=Axis(levels=controllers), mass=Axis(levels=(0.0,))
        )
    base = c.base()
    for row, d in zip(run_campaign(c, workers=2), draws(c)):
        assert_same_figures(row, fly_single(base, d))


def test_rigid_plant_setup_figures_equal_single_run_path():
    c = Campaign(
        case="1",
        runs=2,
        duration=3.0,
        setup="rigid",
        controller=Axis(levels=("nftsmc", "pid-lqr")),
        swing_deg=Axis(levels=(10.0,)),
    )
    base = c.base()
    rows = run_campaign(c, workers=2)
    for row, d in zip(rows, draws(c)):
        assert_same_figures(row, fly_single(base, d, setup="rigid"))
    paper = run_campaign(replace(c, setup="paper"), workers=2)
    assert rows[0]["max_swing_deg.alpha"] != pytest.approx(paper[0]["max_swing_deg.alpha"], abs=1e-6)  # another plant


def test_draws_are_seeded_within_ranges_and_cycle_the_grid():
    c = Campaign(
        runs=12,
        seed=3,
        controller=Axis(levels=("nftsmc", "lsmc")),
        mass=Axis(levels=(0.3, 0.6, 0.9)),
        stiffness=Axis(low=10.0, high=12.0),
        swing_deg=Axis(levels=(10.0,)),
    )
    a, b = draws(c), draws(c)
    assert a == b
    assert draws(Campaign(runs=12, seed=4, stiffness=Axis(low=10.0, high=12.0))) != a
    assert {(d.controller, d.mass) for d in a[:6]} == {(n, m) for n in ("nftsmc", "lsmc") for m in (0.3, 0.6, 0.9)}
    assert [(d.controller, d.mass) for d in a[6:]] == [(d.controller, d.mass) for d in a[:6]]
    assert all(10.0 <= d.stiffness <= 12.0 for d in a)
    assert all(math.hypot(*d.swing) == pytest.approx(math.radians(10.0)) for d in a)


def test_axes_left_none_are_the_scenarios():
    released = draws(Campaign(case="2", runs=3))
    assert all(d.swing == (math.pi / 4, math.pi / 4) for d in released)  # case 2's release, not a 0 deg default
    assert len({d.mass for d in released}) == 3  # load and cable drawn from the default ranges
    assert all(d.mass == 0.0 for d in draws(Campaign(case="noload", runs=3)))  # noload keeps m = 0
    assert all(d.wind_mean == (0.0, 0.0, 0.0) and d.gust == 0.0 for d in released)  # still air, as the scenario
    assert draws(Campaign(case="2", runs=3, swing_deg=Axis(levels=(0.0,))))[0].swing == (0.0, 0.0)  # given: flown


def test_axis_parsing():
    assert Axis.parse("0.5") == Axis(levels=(0.5,))
    assert Axis.parse("0.2:1.0") == Axis(low=0.2, high=1.0)
    assert Axis.parse("1,2,3") == Axis(levels=(1.0, 2.0, 3.0))
    assert Axis.parse("nftsmc,lsmc", str) == Axis(levels=("nftsmc", "lsmc"))
    with pytest.raises(ValueError):
        Axis.parse("1.0:0.5")


def test_runner_on_two_processes_equals_one_batch_and_reports_progress():
    c = Campaign(
        runs=6,
        duration=0.5,
        controller=Axis(levels=("nftsmc", "lsmc")),
        wind=Axis(low=0.0, high=3.0),
        gust=Axis(levels=(0.5,)),
    )
    seen = []
    rows = run_campaign(c, workers=2, progress=lambda done, total: seen.append((done, total)))
    assert [r["run"] for r in rows] == list(range(6))
    assert seen[-1] == (6 * 500, 6 * 500)
    base = c.base()
    for name in ("nftsmc", "lsmc"):
        group = [d for d in draws(c) if d.controller == name]
        for row, want in zip(fly_batch(base, group), (r for r in rows if r["controller"] == name)):
            assert_same_figures(row, want)
    assert len({r["max_swing_deg.alpha"] for r in rows}) == 6  # the winds differ, so do the flights


def test_unknown_controller_or_gain_is_refused_before_flying():
    with pytest.raises(ValueError, match="unknown controller"):
        run_campaign(Campaign(runs=1, duration=0.1, controller=Axis(levels=("nope",))), workers=1)
    with pytest.raises(ValueError, match="unknown gain"):
        run_campaign(Campaign(runs=1, duration=0.1, gains={"NFT_NOPE": 1.0}), workers=1)


def test_wind_pushes_the_vehicle_downwind():
    c = Campaign(
        runs=2,
        duration=3.0,
        mass=Axis(levels=(0.5,)),
        stiffness=Axis(levels=(16.0,)),
        damping=Axis(levels=(6.0,)),
        wind=Axis(levels=(0.0, 8.0)),
        gust=Axis(levels=(1.0,)),
    )
    calm, windy = fly_batch(c.base(), draws(c))
    assert windy["wind_e_m_s"] ** 2 + windy["wind_n_m_s"] ** 2 == pytest.approx(64.0)
    assert calm["overshoot_m.x"] != pytest.approx(windy["overshoot_m.x"], abs=1e-3)
    assert np.isfinite(windy["max_swing_deg.alpha"])
    assert_same_figures(windy, fly_single(c.base(), draws(c)[1]))  # Scenario.wind: the single path flies it too
