"""The CLI's offline parts: the report subcommand needs no vehicle; bad arguments are refused by argparse."""

import pytest

from gcs.cli import build_parser, main


def test_report_runs_offline_and_answers_a_missing_log(capsys):
    assert main(["report", "/nonexistent/flight.tlog"]) == 1
    assert "cannot read /nonexistent/flight.tlog" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["takeoff"], ["goto", "1", "2"], ["trajectory", "square"], ["fly"]])
def test_malformed_commands_are_refused(argv):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(argv)
    assert exc.value.code == 2


def test_spiral_defaults_are_the_papers_radius_rate_and_duration():
    args = build_parser().parse_args(["trajectory", "spiral"])
    assert (args.radius, args.omega, args.duration, args.rate) == (2.0, 1.0, 15.0, 50.0)
