"""The simulator core: initial states, datagrams in (good, bad, truncated), stepping."""

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sitl.core import SimCore
from sitl.options import SimOptions

AP = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)


def _actuators(time_usec: int, level: float, armed: bool = True) -> bytes:
    return mavlink.MAVLink_hil_actuator_controls_message(
        time_usec, [level] * 4 + [0.0] * 12, 128 if armed else 0, 0
    ).pack(AP)


def test_default_start_is_landed_with_the_load_on_the_ground_and_cable_slack():
    plant = SimCore(SimOptions()).plant
    assert plant.on_ground and plant.ground
    assert plant.load_pos[2] == pytest.approx(0.0, abs=1e-9)
    assert plant.tension == 0.0
    assert plant.cable_length < plant.params.L0


def test_airborne_scenarios_turn_the_ground_off_and_case2_starts_swung():
    core = SimCore(SimOptions(scenario="case2"))
    assert not core.plant.ground
    assert core.plant.swing == pytest.approx((0.7853981, 0.7853981), abs=1e-6)


def test_actuator_message_sets_the_answer_and_the_rotor_commands():
    core = SimCore(SimOptions())
    assert core.receive(_actuators(0, 0.5))
    assert core.answered_us == 0
    assert core.motors.speeds(0.0) == (0.5 * core.plant.params.w_max,) * 4


def test_garbage_and_truncated_datagrams_are_refused_and_parsing_recovers():
    core = SimCore(SimOptions())
    assert not core.receive(b"\x00garbage\xff" * 3)
    good = _actuators(7000, 0.3)
    assert not core.receive(good[:10])  # truncated
    assert core.rejected >= 2
    assert core.receive(good)
    assert core.answered_us == 7000


def test_advance_steps_one_period_and_armed_hover_thrust_lifts_off():
    core = SimCore(SimOptions())
    level = 1.1 * core.plant.params.hover_speed / core.plant.params.w_max
    for _ in range(1000):
        core.receive(_actuators(core.t_us, level))
        core.advance()
    assert core.t_us == 1_000_000
    assert core.plant.pos[2] > core.plant.params.gear_height + 0.05


def _hover(core: SimCore, seconds: float) -> None:
    """Step with constant hover rotor commands, answered like an autopilot would."""
    level = core.plant.params.hover_speed / core.plant.params.w_max
    for _ in range(round(seconds * 1000)):
        core.receive(_actuators(core.t_us, level))
        core.advance()


def test_force_pulse_option_pushes_the_load():
    core = SimCore(SimOptions(scenario="hover", force_pulses=((0.0, 0.2, 3.0, 0.0, 0.0),)))
    _hover(core, 0.3)
    assert core.plant.load_pos[0] - core.plant.pos[0] > 0.02  # pushed east (+x)
    calm = SimCore(SimOptions(scenario="hover"))
    _hover(calm, 0.3)
    assert abs(calm.plant.load_pos[0] - calm.plant.pos[0]) < 1e-6


def test_wind_option_drifts_the_vehicle_downwind():
    core = SimCore(SimOptions(scenario="hover", wind=(0.0, 5.0, 0.0)))
    _hover(core, 1.0)
    assert core.plant.vel[1] > 0.05  # north wind component carries it north
    assert abs(core.plant.vel[0]) < 1e-6


def test_cpu_option_pins_the_simulator_and_a_bad_core_is_refused():
    import os
    import subprocess
    import sys

    from common.cpu import allowed_cpus, cpu_for_instance

    cpus = allowed_cpus()
    assert cpu_for_instance(len(cpus) + 1) == cpus[1 % len(cpus)]
    code = (
        "import os, sys; from common.cpu import pin_to_cpu; pin_to_cpu(int(sys.argv[1])); "
        "print(sorted(os.sched_getaffinity(0)))"
    )
    out = subprocess.run([sys.executable, "-c", code, str(cpus[-1])], capture_output=True, text=True, timeout=30)
    assert out.stdout.strip() == f"[{cpus[-1]}]"
    bad = subprocess.run(
        [sys.executable, "-m", "sitl", "--cpu", str(max(cpus) + 64), "--duration", "0.01"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert bad.returncode != 0 and "cannot run on that core" in bad.stderr
    assert os.sched_getaffinity(0) == set(cpus)  # this process untouched
