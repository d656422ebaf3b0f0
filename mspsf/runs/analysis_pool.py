"""The analysis of independent pieces (one b, one seed) on several processes.

Spawned workers, one per core by default, each with one BLAS thread; results come back in call order, so
the numbers do not depend on the worker count; an error or Ctrl-C kills the workers at once.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import signal
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar
from unittest import mock

__all__ = ["AnalysisPool", "default_workers"]

Result = TypeVar("Result")
ONE_THREAD = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
"""What the workers' environment sets: one BLAS thread each (they are started with it)."""
WARM_IMPORTS = ("mspsf.runs.validation", "mspsf.reports.figures")
"""What each worker imports as it starts."""


def default_workers() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _warm_up() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the workers on Ctrl-C
    for name in WARM_IMPORTS:
        importlib.import_module(name)


class AnalysisPool:
    """Worker processes, started on entering and reused by every stage of a job (``workers`` 1: here;
    ValueError below 1); with ``scheduler`` (``tcp://HOST:PORT``) a Dask cluster's, whose :attr:`client`
    takes the Monte Carlo too.

    >>> with AnalysisPool(1) as pool:
    ...     pool.map(pow, [(2, 10), (3, 2)])
    [1024, 9]
    """

    def __init__(self, workers: int, scheduler: str | None = None) -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers = {workers!r} is not valid; expected an integer >= 1")
        self.workers = workers
        self.scheduler = scheduler
        self._pool: ProcessPoolExecutor | None = None
        self.client: Any = None
        """The Dask client when the pool runs on a cluster, else None."""

    def __enter__(self) -> AnalysisPool:
        if self.scheduler is not None:
            from distributed import Client

            self.client = Client(self.scheduler)
        elif self.workers > 1:
            context = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(self.workers, mp_context=context, initializer=_warm_up)
            with mock.patch.dict(os.environ, ONE_THREAD):  # a worker starts with a submission
                for _ in range(self.workers):
                    self._pool.submit(int)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            if exc[0] is not None:  # queued pieces would still run: stop the workers
                for process in list(self._pool._processes.values()):  # no public way before 3.14
                    process.kill()  # SIGKILL: a SIGTERM ignored where the job started is ignored here
            self._pool.shutdown(wait=exc[0] is None, cancel_futures=True)
            self._pool = None
        if self.client is not None:
            self.client.close()
            self.client = None

    def map(
        self,
        function: Callable[..., Result],
        calls: Sequence[tuple[Any, ...]],
        on_done: Callable[[int], Any] | None = None,
    ) -> list[Result]:
        """``[function(*args) for args in calls]`` on the workers, ``on_done(i)`` as call ``i`` ends, errors
        raised here; ``function`` module-level, a script guarded by ``if __name__ == "__main__":``."""
        if self.client is not None:
            return self._map_on_cluster(function, calls, on_done)
        if self._pool is None or len(calls) <= 1:
            results = []
            for index, args in enumerate(calls):
                results.append(function(*args))
                if on_done is not None:
                    on_done(index)
            return results
        futures = [self._pool.submit(function, *args) for args in calls]
        return _results(futures, as_completed, lambda pending: [f.cancel() for f in pending], on_done)

    def _map_on_cluster(
        self,
        function: Callable[..., Result],
        calls: Sequence[tuple[Any, ...]],
        on_done: Callable[[int], Any] | None,
    ) -> list[Result]:
        from distributed import as_completed as completed_on_cluster

        # the arguments (a b's Monte Carlo runs: megabytes) go to the cluster as data, not in the graph
        scattered = [self.client.scatter(list(args)) for args in calls]
        futures = [self.client.submit(function, *args, pure=False) for args in scattered]
        return _results(futures, completed_on_cluster, self.client.cancel, on_done)


def _results(
    futures: list[Any],
    completed: Callable[[list[Any]], Iterable[Any]],
    cancel: Callable[[list[Any]], Any],
    on_done: Callable[[int], Any] | None,
) -> list[Any]:
    """The results of ``futures`` in order, ``on_done(i)`` as each ends; an error cancels the rest, raised."""
    position = {id(future): index for index, future in enumerate(futures)}
    try:
        for future in completed(futures):
            future.result()
            if on_done is not None:
                on_done(position[id(future)])
    except BaseException:
        cancel(futures)
        raise
    return [future.result() for future in futures]
