"""Attitude models agree near hover; allocation inverts; NED/FRD conversions round-trip and point the right way."""

from __future__ import annotations

import math
import random

import pytest

from common import frames
from common.allocation import rotors_from_wrench, wrench_from_rotors
from sitl.physics import Plant, PlantParams
from tests.physics.conftest import hover_thrust


def test_euler_form_and_rigid_body_agree_near_hover() -> None:
    p = PlantParams()
    plants = {m: Plant(p, model=m, integrator="rk4", ground=False) for m in ("euler", "rigid")}
    for pl in plants.values():
        pl.reset(pos=(0.0, 0.0, 5.0), euler=(0.0, 0.0, 0.4))
    for i in range(1000):  # 1 s of small, changing torques
        t = i * 0.001
        torque = (0.002 * math.sin(5 * t), -0.0015 * math.cos(3 * t), 0.001 * math.sin(2 * t))
        for pl in plants.values():
            pl.step_wrench(hover_thrust(p), torque)
    e, r = plants["euler"], plants["rigid"]
    moved = max(abs(a - b) for a, b in zip(e.euler, (0.0, 0.0, 0.4)))
    assert moved > 0.02  # the torques did turn the vehicle
    assert max(abs(a - b) for a, b in zip(e.euler, r.euler)) < 0.02 * moved
    assert max(abs(a - b) for a, b in zip(e.pos, r.pos)) < 1e-3
    assert e.swing == pytest.approx(r.swing, abs=1e-3)


def test_allocation_round_trips() -> None:
    p = PlantParams()
    rng = random.Random(3)
    for _ in range(200):
        w = tuple(rng.uniform(300.0, 1100.0) for _ in range(4))
        thrust, torque = wrench_from_rotors(p.airframe, w)
        assert rotors_from_wrench(p.airframe, thrust, torque) == pytest.approx(w, rel=1e-12)
    assert p.hover_speed == pytest.approx(746.6, abs=0.1)
    assert rotors_from_wrench(p.airframe, 1e4, (0.0, 0.0, 0.0)) == (p.w_max,) * 4  # clamped high
    assert rotors_from_wrench(p.airframe, -5.0, (0.0, 0.0, 0.0)) == (0.0,) * 4  # clamped low


def test_rotor_layout_signs_are_px4_quad_x() -> None:
    p = PlantParams()
    h = p.hover_speed

    def torque(*w):
        return wrench_from_rotors(p.airframe, w)[1]

    # rear rotors (2, 4) faster: nose down, which is +theta in FLU
    assert torque(h, h + 10, h, h + 10)[1] > 0 and abs(torque(h, h + 10, h, h + 10)[0]) < 1e-12
    # left rotors (2, 3) faster: left side up, +phi in FLU (right wing down)
    assert torque(h, h + 10, h + 10, h)[0] > 0
    # CCW rotors (1, 2) faster: the body turns clockwise seen from above, -psi in FLU (yaw right in NED)
    assert torque(h + 10, h + 10, h, h)[2] < 0


def test_ned_and_frd_conversions_round_trip() -> None:
    rng = random.Random(5)
    for _ in range(100):
        v = (rng.uniform(-9, 9), rng.uniform(-9, 9), rng.uniform(-9, 9))
        assert frames.ned_to_enu(frames.enu_to_ned(v)) == v
        att = (rng.uniform(-1.5, 1.5), rng.uniform(-1.4, 1.4), rng.uniform(-3.1, 3.1))
        assert frames.frd_to_euler(*frames.euler_to_frd(*att)) == pytest.approx(att, abs=1e-12)
        assert frames.euler_from_quaternion(*frames.quaternion_from_euler(*att)) == pytest.approx(att, abs=1e-12)
        w = (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2))
        back = frames.euler_rates_from_body_rates(att, frames.body_rates_from_euler_rates(att, w))
        assert back == pytest.approx(w, abs=1e-9)
        assert frames.rates_frd_to_flu(frames.rates_flu_to_frd(w)) == w


def _accelerate(euler_frd: tuple[float, float, float]) -> tuple[float, float, float]:
    """NED velocity after 0.2 s of 1.2 g thrust at a fixed attitude given in FRD/NED."""
    p = PlantParams(m=0.0)
    plant = Plant(p, model="euler", ground=False)
    plant.reset(pos=(0.0, 0.0, 10.0), euler=frames.frd_to_euler(*euler_frd))
    for _ in range(200):
        plant.step_wrench(1.2 * p.M * p.g / math.cos(0.2), (0.0, 0.0, 0.0))
    return frames.enu_to_ned(plant.vel)


def test_nose_down_pitch_facing_north_accelerates_north_and_reads_negative_pitch() -> None:
    phi, theta, psi = 0.0, 0.2, math.pi / 2  # FLU: +theta is nose down; psi = 90 deg faces north
    roll, pitch, yaw = frames.euler_to_frd(phi, theta, psi)
    assert pitch == pytest.approx(-0.2) and yaw == pytest.approx(0.0)
    n, e, _ = _accelerate((roll, pitch, yaw))
    assert n > 0.3 and abs(e) < 1e-9


def test_right_wing_down_facing_north_accelerates_east() -> None:
    n, e, _ = _accelerate((0.2, 0.0, 0.0))  # FRD roll +0.2: right wing down
    assert e > 0.3 and abs(n) < 1e-9


def test_yaw_east_with_nose_down_accelerates_east() -> None:
    n, e, _ = _accelerate((0.0, -0.2, math.pi / 2))  # heading 90 deg (east), nose down
    assert frames.frd_to_euler(0.0, 0.0, math.pi / 2)[2] == pytest.approx(0.0)  # psi 0: body x east
    assert e > 0.3 and abs(n) < 1e-9


def test_climb_is_negative_down() -> None:
    _, _, d = _accelerate((0.0, 0.0, 0.0))
    assert d < -0.3
