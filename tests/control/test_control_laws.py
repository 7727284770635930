"""Unit tests of the pure control building blocks: powers, channel laws, observer, LQR, tilt."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control.attitude import tilt_from_direction
from autopilot.control.lqr_attitude import lqr_axis_gain
from autopilot.control.observer import RateObserver
from autopilot.control.sliding import ChannelGains, LinearChannel, NftChannel, sat, sig
from common.frames import thrust_direction

GAINS = ChannelGains(c1=0.5, c2=0.85, k=4.0, eps=0.1, mu1=9 / 7, mu2=11 / 7, delta=0.05)


def test_sig_keeps_sign_for_fractional_powers_of_negatives():
    assert sig(-8.0, 1.0 / 3.0) == pytest.approx(-2.0)
    assert sig(8.0, 1.0 / 3.0) == pytest.approx(2.0)
    assert sig(-0.3, 3 / 7) < 0.0 and not math.isnan(sig(-0.3, 3 / 7))
    assert sig(0.0, 3 / 7) == 0.0


def test_sat_is_the_boundary_layer():
    assert sat(0.3) == 0.3 and sat(4.0) == 1.0 and sat(-4.0) == -1.0


def _s_nft(e, ed, g):
    return e + g.c1 * sig(e, g.mu1) + g.c2 * sig(ed, g.mu2)


@pytest.mark.parametrize("e, ed", [(0.4, -0.2), (-0.3, 0.5), (0.05, 0.01), (-1.2, -0.7)])
def test_nft_law_gives_the_reaching_law(e, ed):
    """With xi_ddot = xi_ddot_d + w (so e_ddot = -w), s_dot = -c2 mu2 |e_dot|^(mu2-1) (k s + eps sat(s/D))."""
    w, s, ds = NftChannel(GAINS).evaluate(e, ed)
    assert s == pytest.approx(_s_nft(e, ed, GAINS))
    h = 1e-7
    s_dot = (_s_nft(e + ed * h, ed - w * h, GAINS) - s) / h
    want = -GAINS.c2 * GAINS.mu2 * abs(ed) ** (GAINS.mu2 - 1) * (GAINS.k * s + GAINS.eps * sat(s / GAINS.delta))
    assert s_dot == pytest.approx(want, rel=1e-4, abs=1e-6)
    assert ds == pytest.approx(GAINS.c2 * GAINS.mu2 * abs(ed) ** (GAINS.mu2 - 1))


@pytest.mark.parametrize("e", [0.4, -0.3, 0.0])
def test_nft_law_is_the_textbook_formula_and_continuous_at_zero_error_rate(e):
    """The two-power form equals the five-power textbook form; at e_dot = 0 the equivalent term vanishes."""
    law = NftChannel(GAINS)
    for ed in (0.37, -1.2, 1e-9, -1e-9):
        w, s, ds = law.evaluate(e, ed)
        eq = sig(ed, 2 - GAINS.mu2) * (1 + GAINS.c1 * GAINS.mu1 * abs(e) ** (GAINS.mu1 - 1)) / (GAINS.c2 * GAINS.mu2)
        want_w = eq + GAINS.k * s + GAINS.eps * sat(s / GAINS.delta)
        assert s == pytest.approx(_s_nft(e, ed, GAINS), rel=1e-14, abs=1e-15)
        assert w == pytest.approx(want_w, rel=1e-13, abs=1e-15)
    w0, s0, ds0 = law.evaluate(e, 0.0)
    assert ds0 == 0.0 and s0 == pytest.approx(_s_nft(e, 0.0, GAINS))
    assert w0 == pytest.approx(law.evaluate(e, 1e-15)[0], abs=1e-5)  # e_dot^(3/7) -> 0


def test_linear_law_gives_the_reaching_law():
    g = ChannelGains(c1=1.5, c2=1.0, k=2.0, eps=0.1, mu1=1.0, mu2=1.0, delta=0.05)
    e, ed = 0.3, -0.1
    w, s, ds = LinearChannel(g).evaluate(e, ed)
    assert s == pytest.approx(ed + 1.5 * e)
    s_dot = -w + 1.5 * ed  # e_ddot = -w
    assert s_dot == pytest.approx(-(2.0 * s + 0.1 * sat(s / 0.05)))
    assert ds == 1.0


def test_rate_observer_tracks_a_ramp_exactly_and_a_sine_with_its_stated_lag():
    dt, obs = 0.001, RateObserver(w0=40.0)
    for i in range(1000):
        v = obs.update(0.5 * i * dt, dt)
    assert v == pytest.approx(0.5, abs=1e-4)
    obs.reset()
    t = np.arange(0.0, 3.0, dt)
    v = np.array([obs.update(math.sin(3 * ti), dt) for ti in t])
    lag = 2.0 / 40.0  # 2 zeta / w0
    late = t > 1.0
    assert np.max(np.abs(v[late] - 3 * np.cos(3 * (t[late] - lag)))) < 0.03


def test_rate_observer_attenuates_sensor_noise():
    rng = np.random.default_rng(0)
    dt, obs = 0.001, RateObserver(w0=40.0)
    v = np.array([obs.update(0.01 * rng.standard_normal(), dt) for _ in range(5000)])
    naive = np.std(np.diff(0.01 * rng.standard_normal(5000)) / dt)  # finite differences: ~14 rad/s
    assert np.std(v[1000:]) < 0.05 * naive


def test_lqr_gain_matches_the_double_integrator_solution():
    inertia, q1, q2, r = 0.0211, 400.0, 1.0, 1.0
    k1, k2 = lqr_axis_gain(inertia, q1, q2, r)
    assert k1 == pytest.approx(math.sqrt(q1 / r))  # closed form for a double integrator
    assert k2 == pytest.approx(math.sqrt(q2 / r + 2.0 * inertia * k1 / r))
    poles = np.roots([inertia, k2, k1])
    assert np.all(poles.real < 0.0)


@pytest.mark.parametrize("vx, vy, psi", [(0.2, -0.1, 0.0), (-0.3, 0.25, 0.7), (0.0, 0.4, -2.0)])
def test_tilt_points_the_thrust_axis_along_the_wanted_direction(vx, vy, psi):
    phi, theta = tilt_from_direction(vx, vy, psi, sin_max_tilt=math.sin(1.0))
    a = thrust_direction(phi, theta, psi)
    assert a[0] == pytest.approx(vx, abs=1e-12) and a[1] == pytest.approx(vy, abs=1e-12)


def test_tilt_is_limited():
    phi, theta = tilt_from_direction(3.0, 4.0, 0.3, sin_max_tilt=math.sin(0.5))
    a = thrust_direction(phi, theta, 0.3)
    assert math.acos(a[2]) == pytest.approx(0.5, abs=1e-9)
    assert a[1] / a[0] == pytest.approx(4.0 / 3.0)
