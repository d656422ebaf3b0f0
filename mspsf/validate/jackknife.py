"""Uncertainties from independent seed batches: the delete-one jackknife (the analysis' intervals).

A statistic on the mean of all batches, its Student-t interval (``n - 1`` degrees of freedom) from the
means of all but one (:func:`replicate_means`). Why the jackknife: ``docs/estimators.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.estimate import Estimate, t_quantile

__all__ = [
    "MIN_BATCHES",
    "JackknifeColumn",
    "as_batches",
    "as_scalar",
    "jackknife",
    "jackknife_estimate",
    "jackknife_interval",
    "jackknife_table",
    "replicate_means",
    "replicate_stderr",
    "standard_error",
    "too_few_batches",
]


def as_batches(batches: ArrayLike) -> NDArray[np.float64]:
    """``batches`` as a float array with a leading batch axis of length >= 1."""
    array = np.asarray(batches, dtype=np.float64)
    if array.ndim < 1 or array.shape[0] < 1:
        raise ValueError(f"batches has shape {array.shape}; expected a leading batch axis of length >= 1")
    return array


def as_scalar(value: Any) -> tuple[float, str]:
    """A statistic's value and reason: an :class:`Estimate`'s, or a scalar's with no reason."""
    if isinstance(value, Estimate):
        return value.value, value.reason
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != 0:
        raise ValueError(f"statistic returns shape {array.shape}; expected a scalar")
    return float(array), ""


def standard_error(
    batches: ArrayLike,
    statistic: Callable[[NDArray[np.float64]], Any] | None = None,
    *,
    level: float = 0.95,
) -> Estimate:
    """Statistic of the batch mean, +- t_{n-1} times the standard error ``std(ddof=1) / sqrt(n)`` of its
    finite per-batch values (no interval below 2); no ``statistic``: scalar batches and their mean.

    >>> e = standard_error([1.0, 2.0, 3.0, 4.0])
    >>> e.value, round(e.stderr, 4)
    (2.5, 0.6455)
    """
    array = as_batches(batches)
    if statistic is None:
        if array.ndim != 1:
            raise ValueError(f"batches has shape {array.shape}; without a statistic expected 1-D scalars")

        def statistic(m: NDArray[np.float64]) -> float:
            return float(m)

    value, reason = as_scalar(statistic(array.mean(axis=0)))
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    per_batch = np.array([as_scalar(statistic(b))[0] for b in array])
    finite = per_batch[np.isfinite(per_batch)]
    dropped = per_batch.size - finite.size
    note = f"{dropped} of {per_batch.size} batches gave NaN and were dropped" if dropped else ""
    if finite.size < 2:
        return Estimate(
            value, reason=f"{finite.size} batch(es) with a finite statistic; need >= 2", note=note
        )
    se = float(np.std(finite, ddof=1) / math.sqrt(finite.size))
    t = t_quantile(level, finite.size - 1)
    return Estimate(
        value, value - t * se, value + t * se, stderr=se, level=level, method="standard-error", note=note
    )


Statistic = Callable[[NDArray[np.float64]], Any]
"""An estimator on one profile (bins bound beforehand), ``f(profile) -> Estimate | float``, or a tuple
of them for a key that is a tuple of column names (one evaluation fills them all)."""
MIN_BATCHES = 2
"""The fewest batches that give a jackknife interval."""


def too_few_batches(n: int) -> str:
    """The reason a statistic of ``n`` batches has no interval."""
    return f"{n} batch{'es' if n != 1 else ''}: no interval (the jackknife needs >= {MIN_BATCHES})"


@dataclass(frozen=True, eq=False)
class JackknifeColumn:
    """One statistic at each row of a batched table: its estimates, and its value on each delete-one
    replicate mean, shape (batches, rows) (no batches below :data:`MIN_BATCHES`)."""

    estimates: tuple[Estimate, ...]
    replicates: NDArray[np.float64]

    @property
    def values(self) -> NDArray[np.float64]:
        return np.array([e.value for e in self.estimates])

    @property
    def stderr(self) -> NDArray[np.float64]:
        """The jackknife standard errors (units of the statistic), NaN without an interval."""
        return np.array([e.stderr for e in self.estimates])


def jackknife_table(
    profiles: ArrayLike,
    statistics: Mapping[str | tuple[str, ...], Statistic],
    *,
    level: float = 0.95,
    replicates: bool = True,
) -> dict[str, JackknifeColumn]:
    """Each statistic of each row's batch-mean profile, with its delete-one jackknife interval.

    ``profiles`` (batches, rows, bins), the replicate means made once; no intervals below :data:`MIN_BATCHES`
    batches or with ``replicates=False``; ValueError for another shape or a column named twice.

    >>> t = jackknife_table([[[1.0]], [[2.0]], [[3.0]], [[4.0]]], {"mean": lambda p: float(p[0])})
    >>> t["mean"].values.tolist(), round(t["mean"].estimates[0].stderr, 4)  # the mean's standard error
    ([2.5], 0.6455)
    """
    batches = as_batches(profiles)
    if batches.ndim != 3:
        raise ValueError(f"profiles has shape {batches.shape}; expected (batches, rows, bins)")
    n, rows = batches.shape[:2]
    central = batches.mean(axis=0)
    means = list(replicate_means(batches)) if replicates and n >= MIN_BATCHES else []
    names = [name for key in statistics for name in (key if isinstance(key, tuple) else (key,))]
    if len(set(names)) != len(names):
        raise ValueError(f"statistics name a column twice: {names}")
    table: dict[str, JackknifeColumn] = {}
    for key, statistic in statistics.items():
        centres = [_evaluate(statistic, central[j], key) for j in range(rows)]
        width = len(key) if isinstance(key, tuple) else 1
        reps = np.array(
            [[[as_scalar(v)[0] for v in _evaluate(statistic, m[j], key)] for j in range(rows)] for m in means]
        ).reshape(len(means), rows, width)
        for k, name in enumerate(key if isinstance(key, tuple) else (key,)):
            estimates = tuple(
                _with_interval(centres[j][k], reps[:, j, k], level, n if replicates else None)
                for j in range(rows)
            )
            table[name] = JackknifeColumn(estimates, reps[:, :, k])
    return table


def _evaluate(
    statistic: Statistic, profile: NDArray[np.float64], key: str | tuple[str, ...]
) -> tuple[Any, ...]:
    """The statistic's values on one profile, one per name of ``key``."""
    result = statistic(profile)
    if not isinstance(key, tuple):
        return (result,)
    if not isinstance(result, tuple | list) or len(result) != len(key):
        raise ValueError(f"the statistic of {key} returned {result!r}; expected {len(key)} values")
    return tuple(result)


def _with_interval(centre: Any, replicates: NDArray[np.float64], level: float, n: int | None) -> Estimate:
    value, reason = as_scalar(centre)
    note = centre.note if isinstance(centre, Estimate) else ""
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    if replicates.size == 0:
        return Estimate(value, reason=too_few_batches(n) if n is not None else "", note=note)
    return jackknife_interval(value, replicates, level=level, note=note)


def jackknife(batches: ArrayLike, statistic: Statistic, *, level: float = 0.95) -> Estimate:
    """Statistic of the batch mean (axis 0) with its jackknife interval: one row of :func:`jackknife_table`.

    >>> e = jackknife([1.0, 2.0, 3.0, 4.0], lambda m: float(m))
    >>> e.value, round(e.stderr, 4)  # the mean's jackknife error is its plain standard error
    (2.5, 0.6455)
    """
    array = as_batches(batches)
    flat = array.reshape(array.shape[0], 1, -1)
    column = jackknife_table(flat, {"s": lambda p: statistic(p.reshape(array.shape[1:]))}, level=level)
    return column["s"].estimates[0]


def jackknife_interval(
    value: float,
    replicates: ArrayLike,
    *,
    level: float = 0.95,
    what: str = "leave-one-out replicates",
    note: str = "",
) -> Estimate:
    """``value`` with the jackknife interval ``+- t_{n-1} stderr`` of its ``replicates`` (one per left-out
    batch; :func:`replicate_stderr`). A NaN replicate: no interval, a reason counting them (``what``).

    >>> round(jackknife_interval(2.5, [2.0 + 2 / 3, 2.0 + 1 / 3, 3.0, 2.0]).stderr, 4)
    0.6455
    """
    reps = np.asarray(replicates, dtype=np.float64)
    n = reps.size
    bad = int((~np.isfinite(reps)).sum())
    if bad:
        return Estimate(value, reason=f"{bad} of {n} {what} are NaN: no interval", note=note)
    se = float(replicate_stderr(reps))
    t = t_quantile(level, n - 1)
    return Estimate(
        value, value - t * se, value + t * se, stderr=se, level=level, method="jackknife-t", note=note
    )


def jackknife_estimate(
    value: float, replicates: ArrayLike, *, level: float = 0.95, reason: str = ""
) -> Estimate:
    """:func:`jackknife_interval` of ``value``, or NaN with ``reason`` (or a generic one) if ``value`` is NaN.

    >>> e = jackknife_estimate(2.0, [2.5, 2.0, 1.5])
    >>> e.method, round(e.stderr, 4)
    ('jackknife-t', 0.5774)
    """
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    return jackknife_interval(value, replicates, level=level)


def replicate_means(batches: NDArray[np.float64]) -> Iterator[NDArray[np.float64]]:
    """Yield the mean of all batches (axis 0) but one, for each batch in turn.

    >>> [float(m) for m in replicate_means(np.array([1.0, 2.0, 3.0]))]
    [2.5, 2.0, 1.5]
    """
    n = batches.shape[0]
    if n < 2:
        raise ValueError(f"batches has {n} batch; the jackknife needs >= 2")
    total = batches.sum(axis=0)
    for batch in batches:
        yield (total - batch) / (n - 1)


def replicate_stderr(replicates: ArrayLike) -> NDArray[np.float64]:
    """Jackknife standard error along axis 0 (the replicates): ``sqrt((n - 1) / n sum (theta_i - mean)^2)``.

    >>> float(replicate_stderr(np.array([2.5, 2.0, 1.5])).round(4))
    0.5774
    """
    reps = np.asarray(replicates, dtype=np.float64)
    n = reps.shape[0]
    return np.sqrt((n - 1) / n * np.sum((reps - reps.mean(axis=0)) ** 2, axis=0))
