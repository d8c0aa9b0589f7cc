"""Where jobs run (purl_gym_agents.common.executors): a worker process that dies has its
jobs run again, each job's result is yielded once, and workers that keep dying fail the run.

The jobs are standard-library calls (``time.sleep``, ``os._exit``), so the spawned workers
start in a fraction of a second; the benchmark's own worker kills are in test_resume.py.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time

import pytest

from purl_gym_agents.common.executors import WORKER_RETRIES, run_jobs


def test_a_killed_worker_process_has_its_jobs_run_again() -> None:
    jobs = [(0.3,)] * 6
    finished: list[int] = []
    killed = []
    for i, _ in run_jobs(time.sleep, jobs, "process", workers=2):
        finished.append(i)
        if not killed:  # four jobs still to run: the pool is busy
            killed = [p.pid for p in multiprocessing.active_children()][:1]
            os.kill(killed[0], signal.SIGKILL)
    assert killed
    assert sorted(finished) == list(range(len(jobs)))


def test_workers_that_keep_dying_fail_the_run_naming_the_retries() -> None:
    with pytest.raises(RuntimeError, match=f"died {WORKER_RETRIES + 1} times.*1 of 1 jobs"):
        list(run_jobs(os._exit, [(3,)], "process", workers=2))
