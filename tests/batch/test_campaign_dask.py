"""`qspse campaign` streamed to disk, resumed, and flown on a real Dask cluster (a scheduler and worker
processes on loopback, a fresh port each time): the same metrics.csv, byte for byte, as the local run;
a run killed with SIGKILL resumes to the same table; a worker killed mid-run costs only its batch;
bad input is refused in one line with exit code 2 and nothing written."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from qspse.cluster import LoopbackCluster

pytestmark = pytest.mark.process

#: a small campaign of 6 batches of 2 vehicles (two laws, a drawn load, a fixed swing)
CAMPAIGN = (
    "--runs",
    "12",
    "--duration",
    "0.4",
    "--controller",
    "nftsmc,lsmc",
    "--mass",
    "0.3:0.8",
    "--swing",
    "5",
    "--seed",
    "3",
    "--batch",
    "2",
    "--no-plots",
)
BATCHES = 6
TIMEOUT_S = 600


def qspse(*args: str, timeout: float = TIMEOUT_S) -> subprocess.CompletedProcess:
    """Run the qspse command in a fresh interpreter."""
    return subprocess.run(
        [sys.executable, "-m", "qspse.cli", *args], capture_output=True, text=True, timeout=timeout, check=False
    )


def start_qspse(*args: str) -> subprocess.Popen:
    """Start the qspse command in its own process group (so it can be killed with its pool)."""
    return subprocess.Popen(
        [sys.executable, "-m", "qspse.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def wait_for_batches(out: Path, n: int, proc: subprocess.Popen) -> None:
    """Wait until out holds at least n finished batch files (the run still going)."""
    deadline = time.monotonic() + TIMEOUT_S
    while len(list((out / "batches").glob("batch-*.csv"))) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)


@pytest.fixture(scope="module")
def local_table(tmp_path_factory) -> bytes:
    """metrics.csv of the campaign flown uninterrupted on local processes."""
    out = tmp_path_factory.mktemp("local") / "c"
    r = qspse("campaign", *CAMPAIGN, "--workers", "2", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert len(list((out / "batches").glob("batch-*.csv"))) == BATCHES
    return (out / "metrics.csv").read_bytes()


@pytest.fixture
def cluster():
    """A Dask scheduler and two single-threaded workers on 127.0.0.1, stopped after the test."""
    with LoopbackCluster(workers=2) as c:
        yield c


def test_campaign_on_a_dask_cluster_writes_the_local_table(local_table, cluster, tmp_path):
    out = tmp_path / "dask"
    r = qspse("campaign", *CAMPAIGN, "--cluster", cluster.address, "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert (out / "metrics.csv").read_bytes() == local_table
    assert "100.0% 12/12 flights" in r.stderr and "flights/s" in r.stderr  # plain progress lines, not a tty


def test_killed_campaign_resumes_to_the_uninterrupted_table_and_partial_report(local_table, tmp_path):
    out = tmp_path / "c"
    proc = start_qspse("campaign", *CAMPAIGN, "--workers", "1", "--out", str(out))
    wait_for_batches(out, 2, proc)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()
    assert not (out / "metrics.csv").exists()  # nothing claims to be complete
    kept = {p.name: p.stat().st_mtime_ns for p in (out / "batches").glob("batch-*.csv")}
    assert 2 <= len(kept) < BATCHES

    partial = qspse("campaign", "report", str(out))  # the report of a partial run
    assert partial.returncode == 0, partial.stderr
    assert "**Partial run**" in (out / "summary.md").read_text()
    assert (out / "metrics-partial.csv").exists() and (out / "index.html").exists()
    assert not (out / "metrics.csv").exists()

    again = qspse("campaign", *CAMPAIGN, "--workers", "2", "--out", str(out))
    assert again.returncode == 0, again.stderr
    assert f"resuming, {len(kept)} of {BATCHES} batches done" in again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in (out / "batches").glob("batch-*.csv") if p.name in kept} == kept
    assert (out / "metrics.csv").read_bytes() == local_table
    assert not (out / "metrics-partial.csv").exists()
    assert "Partial" not in (out / "summary.md").read_text()

    rebuilt = qspse("campaign", "report", str(out))  # rebuilt from the streamed batches: the same table
    assert rebuilt.returncode == 0, rebuilt.stderr
    assert (out / "metrics.csv").read_bytes() == local_table


def test_worker_killed_mid_run_costs_only_its_batch(local_table, cluster, tmp_path):
    out = tmp_path / "dask"
    proc = start_qspse("campaign", *CAMPAIGN, "--cluster", cluster.address, "--out", str(out))
    wait_for_batches(out, 1, proc)
    cluster.kill_worker(0)  # busy with its next batch: the scheduler gives that batch to the other worker
    _, err = proc.communicate(timeout=TIMEOUT_S)
    assert proc.returncode == 0, err
    assert (out / "metrics.csv").read_bytes() == local_table  # every flight, the same figures


def _free_port() -> int:
    """A loopback port nobody listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize(
    "args, reason",
    [
        (["--plant", "bogus"], "--plant"),
        (["--controller", "nope"], "unknown controller"),
        (["--mass", "1.0:0.2"], "--mass"),
        (["--mass", ","], "--mass"),
        (["--runs", "0"], "--runs"),
        (["--runs", "many"], "--runs"),
        (["--batch", "0"], "--batch"),
        (["--cluster", "tcp://127.0.0.1:PORT"], "cannot reach the Dask scheduler"),
        (["--cluster", "localhost"], "not a scheduler address"),
    ],
)
def test_bad_input_is_refused_in_one_line_and_writes_nothing(args, reason, tmp_path):
    args = [a.replace("PORT", str(_free_port())) for a in args]
    out = tmp_path / "x"
    r = qspse("campaign", "--runs", "2", "--duration", "0.1", "--out", str(out), *args)
    assert r.returncode == 2, r.stderr
    assert reason in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not out.exists()


def test_a_changed_specification_in_a_used_folder_is_refused(tmp_path):
    out = tmp_path / "c"
    first = qspse("campaign", "--runs", "2", "--duration", "0.1", "--workers", "1", "--no-plots", "--out", str(out))
    assert first.returncode == 0, first.stderr
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    r = qspse("campaign", "--runs", "2", "--duration", "0.1", "--seed", "1", "--out", str(out))
    assert r.returncode == 2
    assert "holds another campaign" in r.stderr and "seed" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
