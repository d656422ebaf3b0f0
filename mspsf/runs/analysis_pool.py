"""The analysis of independent pieces (one b, one seed) on several processes.

The Monte Carlo runs on every core by itself (Dr.Jit's threads); the analysis (fits, permutation
tests) is single-threaded numpy/scipy, so its pieces run in worker processes, one per core by
default. The workers are spawned, not forked (the parent holds Dr.Jit's threads), and import only
the analysis (no Dr.Jit); each runs its BLAS on one thread (with two threads per worker on this
2-core machine the transport solves took 4-7x longer). Results come back in the order of the calls
whatever order they finish in, so the numbers do not depend on the worker count.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar
from unittest import mock

__all__ = ["default_workers", "run_pieces"]

Result = TypeVar("Result")
ONE_THREAD = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
"""What the workers' environment sets: one BLAS thread each (they are started with it)."""


def default_workers() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def run_pieces(
    function: Callable[..., Result],
    calls: Sequence[tuple[Any, ...]],
    workers: int,
    on_done: Callable[[int], Any] | None = None,
) -> list[Result]:
    """``[function(*args) for args in calls]``, on up to ``workers`` spawned processes (in this one for
    ``workers <= 1`` or a single call); ``on_done(i)`` is called as call ``i`` finishes (progress). An
    exception in a piece is raised here. ``function`` must be importable (a module-level function), and
    a script that calls this with ``workers > 1`` needs the ``if __name__ == "__main__":`` guard (the
    workers import the main module)."""
    if workers < 1:
        raise ValueError(f"workers = {workers!r} is not valid; expected >= 1")
    if workers == 1 or len(calls) <= 1:
        results = []
        for index, args in enumerate(calls):
            results.append(function(*args))
            if on_done is not None:
                on_done(index)
        return results
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(calls)), mp_context=context) as pool:
        with mock.patch.dict(os.environ, ONE_THREAD):  # the workers start on the first submissions
            futures = {pool.submit(function, *args): index for index, args in enumerate(calls)}
        try:
            for future in as_completed(futures):
                future.result()
                if on_done is not None:
                    on_done(futures[future])
        except BaseException:  # an error or Ctrl-C: the queued pieces are dropped, not run
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        return [future.result() for future in futures]
