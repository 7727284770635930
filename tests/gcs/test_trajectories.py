"""Offboard trajectories: the paper's spiral, and velocity / acceleration that are the true derivatives."""

import math

import pytest

from gcs.trajectories import TRAJECTORIES, Shape, spiral


def test_spiral_defaults_are_the_papers_case_3():
    s = Shape(climb=0.5)
    for t in (0.0, 1.0, 7.5):
        p = spiral(t, s)
        assert p.pos == pytest.approx((2 * math.sin(t), 2 * math.cos(t), 0.5 * t))


@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
def test_velocity_and_acceleration_are_the_derivatives_of_position(name):
    fn, s, h = TRAJECTORIES[name], Shape(center=(1.0, -2.0), z0=3.0, radius=1.5, omega=0.7, climb=0.2), 1e-4
    for t in (0.3, 2.0, 9.0):
        a, b, c = fn(t - h, s), fn(t, s), fn(t + h, s)
        vel = tuple((c.pos[i] - a.pos[i]) / (2 * h) for i in range(3))
        acc = tuple((c.vel[i] - a.vel[i]) / (2 * h) for i in range(3))
        assert b.vel == pytest.approx(vel, abs=1e-6)
        assert b.acc == pytest.approx(acc, abs=1e-5)


def test_shapes_are_centred_where_asked():
    s = Shape(center=(4.0, 5.0), z0=2.0, radius=1.0)
    assert TRAJECTORIES["circle"](0.0, s).pos == pytest.approx((5.0, 5.0, 2.0))
    assert TRAJECTORIES["figure8"](0.0, s).pos == pytest.approx((4.0, 5.0, 2.0))
