"""Command-line options of the simulator."""

import math

import pytest

from sitl.options import SimOptions, parse


def test_defaults_are_lockstep_real_time_on_the_ground_at_1khz():
    opts = parse([])
    assert opts == SimOptions()
    assert (opts.port, opts.period_us, opts.speed, opts.free_run, opts.scenario) == (4560, 1000, 1.0, False, "ground")


def test_instance_rates_physics_and_angles_in_degrees():
    opts = parse(
        [
            "-i",
            "3",
            "--rate",
            "400",
            "--load-mass",
            "0.2",
            "--cable-k",
            "12",
            "--scenario",
            "case2",
            "--swing",
            "10",
            "-20",
            "--yaw",
            "90",
            "--speed",
            "max",
            "--swing-pulse",
            "5",
            "1",
            "2",
            "2",
        ]
    )
    assert opts.port == 4563 and opts.period_us == 2500 and opts.speed is None
    assert opts.load_mass == 0.2 and opts.cable_k == 12.0
    assert opts.swing == pytest.approx((math.radians(10), math.radians(-20)))
    assert opts.yaw == pytest.approx(math.pi / 2)
    assert opts.swing_pulses == ((5.0, 1.0, 2.0, 2.0),)


@pytest.mark.parametrize(
    "argv",
    [
        ["--speed", "0"],
        ["--speed", "fast"],
        ["--free-run", "--speed", "max"],
        ["--load-mass", "-1"],
        ["--rate", "2000"],
        ["--instance", "-1"],
        ["--scenario", "moon"],
    ],
)
def test_bad_options_are_refused(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        parse(argv)
    assert exc.value.code == 2
    assert "error" in capsys.readouterr().err


def test_bind_defaults_to_loopback():
    assert parse([]).bind == "127.0.0.1" and parse(["--bind", "0.0.0.0"]).bind == "0.0.0.0"
