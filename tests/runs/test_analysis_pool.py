"""The analysis pool: pieces on spawned processes, results in the order of the calls."""

import math
import operator
import os
import signal
import time

import pytest

from mspsf.runs.analysis_pool import AnalysisPool, default_workers


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_in_the_order_of_the_calls(workers):
    calls = [(2, 10), (3, 2), (5, 1), (7, 0)]
    done = []
    with AnalysisPool(workers) as pool:
        assert pool.map(operator.pow, calls, on_done=done.append) == [1024, 9, 5, 1]
    assert sorted(done) == [0, 1, 2, 3]


def test_an_error_in_a_worker_is_raised_here_and_the_rest_is_not_waited_for():
    """Leaving the pool on an error stops the workers: a piece still running (15 s) is not waited for.
    The workers are started with SIGTERM ignored, as a job may be started (a worker inherits it): a
    stop by SIGTERM fails this test, SIGKILL does not."""
    calls = [(time.sleep, 15), (math.sqrt, -1.0), (time.sleep, 15), (time.sleep, 15)]
    previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        with pytest.raises(ValueError, match="math domain error"):
            with AnalysisPool(2) as pool:
                workers = list(pool._pool._processes.values())
                assert len(workers) == 2
                pool.map(operator.call, calls)
    finally:
        signal.signal(signal.SIGTERM, previous)
    for process in workers:  # without the stop they would sleep on, and Python's exit would wait
        assert _exit_code_within(process, seconds=5) == -signal.SIGKILL


def _exit_code_within(process, seconds: float) -> int | None:
    """The process's exit code once it has ended, or None if it runs on ``seconds`` later. Polled:
    ``is_alive()`` once said True of a killed worker here (2 in 12 runs), because the executor's own
    thread was reaping it at that moment (the child was gone, its exit code not yet recorded)."""
    deadline = time.monotonic() + seconds
    while process.exitcode is None and time.monotonic() < deadline:
        time.sleep(0.05)
    return process.exitcode


def test_workers_run_one_blas_thread_and_the_parent_is_left_as_it_was(monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    with AnalysisPool(2) as pool:
        seen = pool.map(os.getenv, [("OPENBLAS_NUM_THREADS",), ("OMP_NUM_THREADS",)])
    assert seen == ["1", "1"]
    assert os.environ["OPENBLAS_NUM_THREADS"] == "2" and "OMP_NUM_THREADS" not in os.environ


def test_workers_must_be_positive():
    with pytest.raises(ValueError, match="workers = 0"):
        AnalysisPool(0)
    assert default_workers() >= 1


def test_one_pool_serves_several_stages_with_the_same_workers():
    """The validation enters one pool and maps the b values, then the figures, on it: the second map
    finds the workers the first started (they are not spawned again)."""
    with AnalysisPool(2) as pool:
        first = pool.map(os.getpid, [()] * 6)
        second = pool.map(os.getpid, [()] * 6)
        assert pool.map(operator.pow, [(2, 3), (3, 3)]) == [8, 27]
    assert len(set(first) | set(second)) <= 2 and os.getpid() not in set(first) | set(second)
    with AnalysisPool(1) as here:
        assert here.map(os.getpid, [(), ()]) == [os.getpid()] * 2
