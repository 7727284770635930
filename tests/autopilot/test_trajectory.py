import math
from dataclasses import replace

import pytest

from autopilot import trajectory
from autopilot.param_source import declared_defaults
from autopilot.trajectory import TrajectoryGenerator, TrajectoryLimits

DEFAULT_LIMITS = TrajectoryLimits.from_params(declared_defaults(trajectory.PARAMS))  # the vehicle's

DT = 0.001


def fly(gen, seconds):
    refs = []
    for _ in range(round(seconds / DT)):
        refs.append(gen.step(DT))
    return refs


@pytest.mark.parametrize(
    "target", [(10.0, 0.0, 0.0), (0.0, 0.0, 3.0), (0.0, 0.0, -2.0), (4.0, -3.0, 2.0), (0.2, 0.1, 0.0)]
)
def test_reaches_target_within_limits_without_overshoot(target):
    lim = DEFAULT_LIMITS
    gen = TrajectoryGenerator(lim)
    gen.reset((0.0, 0.0, 0.0))
    gen.set_target(target)
    refs = fly(gen, 20.0)
    d0 = math.dist((0, 0, 0), target)
    u = [c / d0 for c in target]
    for r in refs:
        assert math.hypot(r.vel[0], r.vel[1]) <= lim.speed_xy + 1e-9
        assert -lim.speed_down - 1e-9 <= r.vel[2] <= lim.speed_up + 1e-9
        assert math.sqrt(sum(a * a for a in r.acc)) <= lim.acc + 1e-9
        assert sum(r.pos[i] * u[i] for i in range(3)) <= d0 + 1e-3  # no overshoot past the target (1 mm)
    assert math.dist(refs[-1].pos, target) < 1e-3
    assert gen.at_target()


def test_reference_is_continuous_and_consistent():
    lim = DEFAULT_LIMITS
    gen = TrajectoryGenerator(lim)
    gen.reset((0.0, 0.0, 0.0))
    gen.set_target((5.0, 5.0, 2.0))
    refs = fly(gen, 10.0)
    for a, b in zip(refs, refs[1:]):
        jerk = math.dist(a.acc, b.acc) / DT
        assert jerk <= lim.jerk + 1e-6  # acceleration never steps
        for i in range(3):
            assert abs(b.pos[i] - a.pos[i] - b.vel[i] * DT) < 1e-12  # velocity is the position's derivative
            assert abs(b.vel[i] - a.vel[i] - b.acc[i] * DT) < 1e-12


def test_brakes_from_initial_velocity_and_holds():
    gen = TrajectoryGenerator(DEFAULT_LIMITS)
    gen.reset((0.0, 0.0, 2.0), vel=(2.0, 0.0, 0.0))
    stop = gen.stopping_point()
    assert stop[0] > 0.5  # it keeps going while braking
    refs = fly(gen, 10.0)
    assert max(r.pos[0] for r in refs) <= stop[0] + 0.3
    assert gen.at_target() and abs(refs[-1].pos[2] - 2.0) < 1e-9


def test_speed_override_and_yaw_slew():
    lim = replace(DEFAULT_LIMITS, yaw_rate=1.0)
    gen = TrajectoryGenerator(lim)
    gen.reset((0.0, 0.0, 0.0), yaw=0.0)
    gen.set_target((20.0, 0.0, 0.0), yaw=math.pi / 2, speed_xy=0.5, speed_down=0.2)
    refs = fly(gen, 5.0)
    assert max(math.hypot(r.vel[0], r.vel[1]) for r in refs) <= 0.5 + 1e-9
    assert abs(refs[999].yaw - 1.0) < 1e-6  # 1 rad/s slew
    assert abs(refs[-1].yaw - math.pi / 2) < 1e-9
    gen.set_target((0.0, 0.0, -10.0), speed_down=0.2)
    refs = fly(gen, 5.0)
    assert min(r.vel[2] for r in refs) >= -0.2 - 1e-9
