"""Where independent jobs run: in this process, in worker processes, or as Ray tasks.

The benchmark (episodes of each cell) and multi-seed training (one run per seed) hand
:func:`run_jobs` a top-level function and its argument tuples; each worker builds what it needs
from those arguments, so nothing unpicklable crosses processes. Worker processes are spawned,
not forked: a forked PyBullet client would be shared with the parent. A worker that dies
(killed, out of memory) does not fail the run: its jobs run again, up to
:data:`WORKER_RETRIES` times.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any

__all__ = ["EXECUTORS", "RAY_CONNECT_TIMEOUT_S", "WORKER_RETRIES", "check_executor", "run_jobs"]

EXECUTORS = ("process", "ray")
"""Where jobs run: here or in worker processes (``process``), or as Ray tasks (``ray``)."""
RAY_CONNECT_TIMEOUT_S = 10.0
"""Seconds a Ray ``address`` has to accept a connection before a command gives up."""
WORKER_RETRIES = 3
"""Times the jobs of a worker that died (a process killed, out of memory, a lost Ray node) are
run again before the run fails; an exception raised by a job itself is not retried."""


def _ray_address_answers(address: str, timeout: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Check that the Ray head at ``address`` (``HOST:PORT`` or ``ray://HOST:PORT``) accepts a
    TCP connection within ``timeout`` s (``ray.init`` itself would wait much longer).

    Raises
    ------
    ValueError
        If the address is not ``HOST:PORT``.
    ConnectionError
        If nothing answers there in time.
    """
    import socket

    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"Ray address must be HOST:PORT or ray://HOST:PORT, got {address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise ConnectionError(f"no Ray head answers at {address} within {timeout:g} s "
                              f"({exc.strerror or exc})") from None


def check_executor(executor: str, workers: int, address: str | None = None) -> None:
    """Check where jobs will run before any starts.

    Raises
    ------
    ValueError
        On an unknown executor or a non-positive number of workers.
    ConnectionError
        If the Ray ``address`` does not answer within :data:`RAY_CONNECT_TIMEOUT_S`.
    """
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if workers < 1:
        raise ValueError(f"workers must be positive, got {workers}")
    if executor == "ray" and address not in (None, "auto", "local"):
        _ray_address_answers(address)


def run_jobs(function: Callable[..., Any], jobs: Sequence[tuple], executor: str = "process",
             workers: int = 1, address: str | None = None) -> Iterator[tuple[int, Any]]:
    """Run ``function(*job)`` for every job; yield ``(index of the job, its result)`` as each
    finishes.

    ``executor="process"`` with one worker runs the jobs here, in order; with more, in
    ``workers`` spawned processes. ``executor="ray"`` submits them as Ray tasks of one CPU each
    (on the cluster at ``address``, else a local Ray). The jobs of a worker that dies run
    again (:data:`WORKER_RETRIES`), so a job's result must depend on its arguments alone.
    No jobs start nothing (a resumed benchmark with every chunk done starts no Ray).
    """
    if not jobs:
        return
    if executor == "ray":
        yield from _on_ray(function, jobs, address)
    elif workers == 1:
        for i, job in enumerate(jobs):
            yield i, function(*job)
    else:
        yield from _in_processes(function, jobs, workers)


def _on_ray(function: Callable[..., Any], jobs: Sequence[tuple],
            address: str | None) -> Iterator[tuple[int, Any]]:
    """:func:`run_jobs` as Ray tasks; Ray itself runs a task again whose worker died."""
    import ray

    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False,
             include_dashboard=False)
    remote = ray.remote(num_cpus=1, max_retries=WORKER_RETRIES)(function)
    pending = {remote.remote(*job): i for i, job in enumerate(jobs)}
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1)
        yield pending.pop(done[0]), ray.get(done[0])


def _exit_with(parent: int) -> None:
    """Worker initializer: end this worker once process ``parent`` is gone (a pool's workers
    outlive a parent that was killed, waiting on its queue for ever)."""
    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="exit-with-parent").start()


def _in_processes(function: Callable[..., Any], jobs: Sequence[tuple],
                  workers: int) -> Iterator[tuple[int, Any]]:
    """:func:`run_jobs` in ``workers`` spawned processes. A worker that dies breaks the whole
    pool: the jobs that had not finished then run again in a new one.

    Raises
    ------
    RuntimeError
        If workers died more than :data:`WORKER_RETRIES` times.
    """
    context = multiprocessing.get_context("spawn")
    pending = dict(enumerate(jobs))
    for _ in range(WORKER_RETRIES + 1):
        with ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                 initializer=_exit_with, initargs=(os.getpid(),)) as pool:
            futures = {pool.submit(function, *job): i for i, job in pending.items()}
            for future in as_completed(futures):
                if isinstance(future.exception(), BrokenProcessPool):
                    continue  # ran in (or was queued behind) the worker that died
                i = futures[future]
                del pending[i]
                yield i, future.result()
        if not pending:
            return
    raise RuntimeError(f"worker processes died {WORKER_RETRIES + 1} times (killed, or out of "
                       f"memory); {len(pending)} of {len(jobs)} jobs did not finish")
