"""The analysis pool: pieces on spawned processes, results in the order of the calls."""

import math
import operator
import os

import pytest

from mspsf.runs.analysis_pool import AnalysisPool, default_workers, run_pieces


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_in_the_order_of_the_calls(workers):
    calls = [(2, 10), (3, 2), (5, 1), (7, 0)]
    done = []
    assert run_pieces(operator.pow, calls, workers, on_done=done.append) == [1024, 9, 5, 1]
    assert sorted(done) == [0, 1, 2, 3]


def test_an_error_in_a_worker_is_raised_here():
    with pytest.raises(ValueError, match="math domain error"):
        run_pieces(math.sqrt, [(4.0,), (-1.0,)], 2)


def test_workers_run_one_blas_thread_and_the_parent_is_left_as_it_was(monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    seen = run_pieces(os.getenv, [("OPENBLAS_NUM_THREADS",), ("OMP_NUM_THREADS",)], 2)
    assert seen == ["1", "1"]
    assert os.environ["OPENBLAS_NUM_THREADS"] == "2" and "OMP_NUM_THREADS" not in os.environ


def test_workers_must_be_positive():
    with pytest.raises(ValueError, match="workers = 0"):
        run_pieces(math.sqrt, [(4.0,)], 0)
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
