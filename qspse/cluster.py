"""Campaign batches on a Dask distributed cluster (`qspse campaign --cluster tcp://HOST:8786`).

Each batch of the campaign's plan is one Dask task (`fly_on_worker`), named by the campaign's
digest and the batch index; the client streams the results as the tasks finish. A worker that
dies mid-batch costs that batch only: the scheduler flies it again on another worker.

Workers are Dask's own (`dask worker tcp://HOST:8786 --nthreads 1`), started with
NUMPY_ENV in their environment (numpy without its AVX-512 loops, as the local pool's workers):
a worker whose numpy has those loops on refuses the task rather than give other figures.
`LoopbackCluster` starts a scheduler and workers as processes on this machine (tests, bench).
"""

from __future__ import annotations

import importlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Self

from qspse.campaign import NUMPY_ENV, Campaign, Draw, Progress, fly_job

#: seconds to wait for the scheduler before giving up
CONNECT_TIMEOUT_S = 10.0


class ClusterError(RuntimeError):
    """The cluster cannot be used (unreachable scheduler, a worker without NUMPY_ENV)."""


def _numpy_has_avx512() -> bool:
    """True when this process's numpy dispatches to AVX-512 loops (NUMPY_ENV not applied on a CPU that has them)."""
    try:
        umath = importlib.import_module("numpy._core._multiarray_umath")
    except ImportError:  # numpy 1.x
        umath = importlib.import_module("numpy.core._multiarray_umath")
    features, names = umath.__cpu_features__, NUMPY_ENV["NPY_DISABLE_CPU_FEATURES"].split()
    # the loops numpy dispatches to: numpy 2.4 reports the CPU's AVX512F (not a target of its own) as present whatever
    # NPY_DISABLE_CPU_FEATURES says, and its AVX-512 targets (X86_V4, AVX512_ICL, AVX512_SPR) as off when disabled
    targets = getattr(umath, "__cpu_dispatch__", None) or names
    return any(features.get(name) for name in targets if name in names)


def fly_on_worker(c: Campaign, index: int, batch: Sequence[Draw], topic: str | None = None) -> tuple[int, list[dict]]:
    """A Dask task: fly batch `index` of c's plan; with a topic, log [index, vehicle-steps flown so far] under it
    as the batch goes. ClusterError on a worker whose numpy uses AVX-512 loops."""
    if _numpy_has_avx512():
        raise ClusterError(
            f"worker {os.uname().nodename} runs numpy with AVX-512 loops; start it with "
            f'NPY_DISABLE_CPU_FEATURES="{NUMPY_ENV["NPY_DISABLE_CPU_FEATURES"]}"'
        )
    tick = None
    if topic is not None:
        from distributed import get_worker

        worker, flown = get_worker(), [0]

        def tick(n: int) -> None:
            flown[0] += n
            worker.log_event(topic, [index, flown[0]])

    return index, fly_job(c, batch, tick)


def connect(address: str, timeout_s: float = CONNECT_TIMEOUT_S):
    """A distributed.Client of the scheduler at address; ClusterError naming it when it cannot be reached."""
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - a dependency
        raise ClusterError(f"--cluster needs dask distributed ({exc})") from None
    from distributed.comm import parse_address, parse_host_port
    from distributed.comm.registry import backends

    try:  # a malformed address before a Client exists (a half-built one hangs on its way out)
        scheme, location = parse_address(address)
        if scheme not in backends:
            raise ValueError(f"unknown scheme {scheme!r}")
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except ValueError as exc:
        raise ClusterError(
            f"--cluster {address!r} is not a scheduler address such as tcp://HOST:8786 ({exc})"
        ) from None
    try:
        return Client(address, timeout=f"{timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ClusterError(f"cannot reach the Dask scheduler at {address}: {reason}") from None


def fly_on_cluster(
    client, c: Campaign, jobs: dict[int, list[Draw]], name: str, progress: Progress | None = None
) -> Iterator[tuple[int, list[dict]]]:
    """Fly the batches `jobs` (plan index -> draws) as tasks on client's cluster, yielding (index, rows) as
    each finishes; `name` (the campaign's digest) names the tasks; progress(vehicle-steps done, in all) about
    4 times a second, from the steps the workers report inside unfinished batches."""
    from distributed import as_completed

    base = c.base()
    steps = round(base.duration / base.dt)
    total = steps * sum(len(b) for b in jobs.values())
    topic = f"qspse-progress-{name}" if progress is not None else None
    inflight: dict[int, int] = {}  # batch -> its vehicle-steps flown (the latest attempt's)
    if topic is not None:
        client.subscribe_topic(topic, lambda event: inflight.__setitem__(*event[1]))
    futures = [
        client.submit(fly_on_worker, c, i, batch, topic, key=f"qspse-{name}-batch-{i:05d}", pure=False)
        for i, batch in jobs.items()
    ]
    finished = 0  # vehicle-steps of the finished batches
    try:
        ready = as_completed(futures, loop=client.loop)
        while not ready.is_empty():
            batch_done = ready.next_batch(block=False)
            for future in batch_done:
                index, rows = future.result()
                finished += steps * len(rows)
                inflight.pop(index, None)
                future.release()
                yield index, rows
            if progress is not None:
                progress(finished + sum(v for k, v in list(inflight.items()) if k in jobs), total)
            if not batch_done:
                time.sleep(0.25)
    finally:
        client.cancel(futures)
        if topic is not None:
            client.unsubscribe_topic(topic)
    if progress is not None:
        progress(total, total)


def workers_of(client) -> int:
    """Threads the cluster offers now (0: no worker yet)."""
    return sum(client.nthreads().values())


class LoopbackCluster:
    """A Dask scheduler and `workers` single-threaded worker processes on 127.0.0.1 (a fresh port), each
    in its own process group, with NUMPY_ENV; `address` once started; `kill_worker(i)` kills one with SIGKILL."""

    def __init__(self, workers: int = 2, env: dict[str, str] | None = None) -> None:
        self.n, self.env = workers, {**os.environ, **NUMPY_ENV, **(env or {})}
        self.scheduler: subprocess.Popen | None = None
        self.workers: list[subprocess.Popen] = []
        self.address = ""
        self._dir = Path(tempfile.mkdtemp(prefix="qspse-dask-"))

    def _spawn(self, log: str, *args: str) -> subprocess.Popen:
        """A Dask command (distributed's CLI through this interpreter) in its own process group, stderr to log."""
        with (self._dir / log).open("w") as err:
            return subprocess.Popen(
                [sys.executable, "-m", *args],
                env=self.env,
                cwd=self._dir,
                start_new_session=True,
                stdout=subprocess.DEVNULL,
                stderr=err,
            )

    def start(self, timeout_s: float = 60.0) -> Self:
        """Start the scheduler, then the workers; return once they have all joined."""
        file = self._dir / "scheduler.json"
        self.scheduler = self._spawn(
            "scheduler.log",
            "distributed.cli.dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(file),
        )
        deadline = time.monotonic() + timeout_s
        while not file.exists():
            if time.monotonic() > deadline or self.scheduler.poll() is not None:
                raise ClusterError("the Dask scheduler did not start")
            time.sleep(0.1)
        import json

        while not self.address:
            try:
                self.address = json.loads(file.read_text())["address"]
            except (ValueError, KeyError):
                time.sleep(0.1)
        for _ in range(self.n):
            self.add_worker()
        client = connect(self.address)
        try:
            client.wait_for_workers(self.n, timeout=max(1.0, deadline - time.monotonic()))
        finally:
            client.close()
        return self

    def add_worker(self) -> subprocess.Popen:
        """Start one more single-threaded worker (no nanny: killing it kills the worker)."""
        self.workers.append(
            self._spawn(
                f"worker-{len(self.workers)}.log",
                "distributed.cli.dask_worker",
                self.address,
                "--nthreads",
                "1",
                "--no-nanny",
                "--no-dashboard",
                "--memory-limit",
                "0",
            )
        )
        return self.workers[-1]

    def kill_worker(self, i: int) -> None:
        """SIGKILL worker i's process group."""
        try:
            os.killpg(self.workers[i].pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.workers[i].wait()

    def stop(self) -> None:
        """Stop every process this cluster started (by its own process group) and remove its folder."""
        for p in [*self.workers, *([self.scheduler] if self.scheduler else [])]:
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                    p.wait(10)
                except (ProcessLookupError, subprocess.TimeoutExpired):
                    try:
                        os.killpg(p.pid, signal.SIGKILL)
                    except ProcessLookupError:
                        pass
                    p.wait()
        shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> Self:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
