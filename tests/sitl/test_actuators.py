"""Rotor commands from HIL_ACTUATOR_CONTROLS: scaling, clamping, bad values, disarm and staleness."""

import math

from sitl.actuators import SAFETY_ARMED, MotorInput

W_MAX = 1200.0


def test_controls_scale_to_w_max_and_are_clamped_to_0_1():
    motors = MotorInput(W_MAX)
    assert motors.apply([0.5, 0.25, 1.5, -0.2] + [0.0] * 12, SAFETY_ARMED, 0.0) is None
    assert motors.speeds(0.0) == (600.0, 300.0, 1200.0, 0.0)


def test_non_finite_command_is_refused_and_the_previous_one_kept():
    motors = MotorInput(W_MAX)
    motors.apply([0.5] * 4, SAFETY_ARMED, 0.0)
    why = motors.apply([0.5, math.nan, 0.5, 0.5], SAFETY_ARMED, 0.001)
    assert why is not None and "non-finite" in why
    assert motors.speeds(0.001) == (600.0,) * 4


def test_disarmed_commands_stop_the_motors():
    motors = MotorInput(W_MAX)
    motors.apply([0.5] * 4, 0, 0.0)
    assert motors.speeds(0.0) == (0.0,) * 4
    assert not motors.armed


def test_motors_stop_when_commands_stop_for_half_a_second_of_sim_time():
    motors = MotorInput(W_MAX, timeout_s=0.5)
    assert motors.speeds(0.0) == (0.0,) * 4  # nothing received yet
    motors.apply([0.5] * 4, SAFETY_ARMED, 1.0)
    assert motors.speeds(1.5) == (600.0,) * 4
    assert motors.speeds(1.501) == (0.0,) * 4
    assert motors.stale(1.501)
    motors.apply([0.5] * 4, SAFETY_ARMED, 2.0)
    assert motors.speeds(2.0) == (600.0,) * 4
