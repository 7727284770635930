"""gcs/report.py on the tlog the demo recorded, and its answers to bad input."""

from gcs.report import FIGURES, main


def test_report_from_the_demo_tlog(demo_run, tmp_path, capsys):
    _code, _output, out, _summary = demo_run
    dest = tmp_path / "rep"
    assert main([str(out / "autopilot.tlog"), "--out", str(dest)]) == 0
    assert capsys.readouterr().out.strip() == str(dest / "index.html")
    for name in FIGURES:
        assert (dest / f"{name}.png").stat().st_size > 10_000  # a drawn figure, not an empty canvas
    index = (dest / "index.html").read_text()
    assert "AUTO.TAKEOFF" in index and "OFFBOARD" in index and "AUTO.LAND" in index  # the mode sequence
    assert "complete" in index


def test_report_refuses_a_missing_or_foreign_file(tmp_path, capsys):
    assert main([str(tmp_path / "nope.tlog")]) == 1
    assert "cannot read" in capsys.readouterr().err
    junk = tmp_path / "junk.tlog"
    junk.write_bytes(b"not a tlog at all" * 10)
    assert main([str(junk), "--out", str(tmp_path / "r")]) == 1
    assert "no simulator frames" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
