"""Uncertainties from independent seed batches: the jackknife, the bootstrap and the standard error.

A Monte Carlo run is split into ``n`` batches with independent seeds and equal photon counts; the
combined estimate of any tally is the mean over batches, and a derived statistic (a FWHM, a fitted
shift) is computed from that mean. The bootstrap resamples the *batches* with replacement (not bins or
photons, which are correlated within a batch), recomputes the mean and then the statistic, and reads
the interval off the replicates:

* ``"percentile"``: ``[q_(1-level)/2, q_(1+level)/2]`` of the replicates;
* ``"basic"``: ``[2 theta - q_(1+level)/2, 2 theta - q_(1-level)/2]`` (reflects a skewed bias).

``stderr`` is the standard deviation of the replicates. With few batches the bootstrap spread is low
by ``sqrt((n - 1) / n)`` and its tails are coarse; a note says so below 10 batches. The generator is
``numpy.random.default_rng(seed)`` with a fixed default seed, so intervals are reproducible.

:func:`jackknife` leaves out one batch at a time and gives a Student-t interval at ``n - 1`` degrees
of freedom; it is the default of the analysis (:func:`replicate_means` and
:func:`interval_from_replicates` serve both schemes), because with 8 batches the bootstrap's intervals
covered the truth in only 86-90 % of cases where the jackknife's covered 95 % (``docs/validation.md``).

:func:`standard_error` is the plain alternative: the statistic is computed per batch and its spread
divided by ``sqrt(n)``, with a Student-t interval around the statistic of the mean (a fair
approximation when the statistic is close to linear over the batch-to-batch scatter).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.estimate import Estimate, t_quantile

__all__ = [
    "bootstrap",
    "bootstrap_replicates",
    "bootstrap_vector",
    "estimate_from_replicates",
    "interval_from_replicates",
    "jackknife",
    "jackknife_interval",
    "replicate_means",
    "replicate_stderr",
    "resample_indices",
    "standard_error",
]

BootstrapMethod = Literal["percentile", "basic"]
IntervalMethod = Literal["jackknife", "percentile", "basic"]
"""How an interval over batches is made: the delete-one jackknife with Student t (the default of the
analysis), or a bootstrap interval (``"percentile"``, ``"basic"``)."""
DEFAULT_RESAMPLES = 1000
DEFAULT_SEED = 0
MIN_FINITE_SHARE = 0.9
"""Below this share of finite replicates the interval is NaN (dropping failures would bias it)."""


def _as_batches(batches: ArrayLike) -> NDArray[np.float64]:
    array = np.asarray(batches, dtype=np.float64)
    if array.ndim < 1 or array.shape[0] < 1:
        raise ValueError(f"batches has shape {array.shape}; expected a leading batch axis of length >= 1")
    return array


def _scalar(value: Any) -> tuple[float, str]:
    if isinstance(value, Estimate):
        return value.value, value.reason
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != 0:
        raise ValueError(
            f"statistic returns shape {array.shape}; expected a scalar (use bootstrap_vector for sequences)"
        )
    return float(array), ""


def resample_indices(
    n_batches: int, n_resamples: int = DEFAULT_RESAMPLES, seed: int = DEFAULT_SEED
) -> NDArray:
    """Batch indices for ``n_resamples`` bootstrap replicates, shape (n_resamples, n_batches).

    >>> resample_indices(3, 2, seed=1).shape
    (2, 3)
    """
    if n_batches < 1:
        raise ValueError(f"n_batches = {n_batches!r} is not valid; expected >= 1")
    if n_resamples < 1:
        raise ValueError(f"n_resamples = {n_resamples!r} is not valid; expected >= 1")
    return np.random.default_rng(seed).integers(0, n_batches, size=(n_resamples, n_batches))


def bootstrap_replicates(
    batches: ArrayLike,
    statistic: Callable[[NDArray[np.float64]], Any],
    *,
    n_resamples: int = DEFAULT_RESAMPLES,
    seed: int = DEFAULT_SEED,
) -> NDArray[np.float64]:
    """The statistic of the mean of each bootstrap resample of the batches.

    Parameters
    ----------
    batches : array_like, shape (n_batches, ...)
        Independent batch estimates of a tally, stacked along axis 0.
    statistic : callable
        Maps a mean tally (shape ``batches.shape[1:]``) to a number, an :class:`Estimate`, or an
        array of numbers (a fixed shape).
    n_resamples : int
        Number of replicates (default 1000).
    seed : int
        Seed of ``numpy.random.default_rng`` (default 0).

    Returns
    -------
    ndarray, shape (n_resamples, *statistic_shape)
        Replicates; NaN where the statistic failed.

    Examples
    --------
    >>> reps = bootstrap_replicates(np.arange(4.0), lambda m: m, n_resamples=5)
    >>> reps.shape
    (5,)
    """
    array = _as_batches(batches)
    out = []
    for idx in resample_indices(array.shape[0], n_resamples, seed):
        value = statistic(array[idx].mean(axis=0))
        if isinstance(value, Estimate):
            value = value.value
        elif isinstance(value, Sequence) and value and isinstance(value[0], Estimate):
            value = [v.value for v in value]
        out.append(np.asarray(value, dtype=np.float64))
    return np.stack(out)


def estimate_from_replicates(
    value: float,
    replicates: ArrayLike,
    *,
    n_batches: int,
    level: float = 0.95,
    method: BootstrapMethod = "percentile",
    reason: str = "",
) -> Estimate:
    """An :class:`Estimate` with a bootstrap interval from the replicates of one scalar statistic.

    Non-finite replicates are dropped (and counted in ``note``); if fewer than 90 % are finite the
    interval is NaN with a reason. ``value`` is the statistic of the full combined estimate.

    >>> e = estimate_from_replicates(0.0, np.linspace(-1, 1, 101), n_batches=20, level=0.9)
    >>> round(e.low, 2), round(e.high, 2), e.method
    (-0.9, 0.9, 'bootstrap-percentile')
    """
    if method not in ("percentile", "basic"):
        raise ValueError(f"method = {method!r} is unknown; valid: 'percentile', 'basic'")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level = {level!r} is outside the valid range 0 < level < 1")
    reps = np.asarray(replicates, dtype=np.float64).ravel()
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    if n_batches < 2:
        return Estimate(value, reason="one batch: the bootstrap needs >= 2 independent batches")
    finite = reps[np.isfinite(reps)]
    dropped = reps.size - finite.size
    note = f"{dropped} of {reps.size} bootstrap replicates failed and were dropped" if dropped else ""
    if n_batches < 10:
        note = "; ".join(
            filter(None, [note, f"bootstrap over only {n_batches} batches: intervals are rough"])
        )
    if finite.size < max(2, MIN_FINITE_SHARE * reps.size):
        return Estimate(
            value,
            reason=f"only {finite.size} of {reps.size} bootstrap replicates gave a finite value",
            note=note,
        )
    q_lo, q_hi = np.quantile(finite, [0.5 - level / 2.0, 0.5 + level / 2.0])
    if method == "basic":
        q_lo, q_hi = 2.0 * value - q_hi, 2.0 * value - q_lo
    return Estimate(
        value,
        float(q_lo),
        float(q_hi),
        stderr=float(np.std(finite, ddof=1)),
        level=level,
        method=f"bootstrap-{method}",
        note=note,
    )


def bootstrap(
    batches: ArrayLike,
    statistic: Callable[[NDArray[np.float64]], Any],
    *,
    n_resamples: int = DEFAULT_RESAMPLES,
    level: float = 0.95,
    method: BootstrapMethod = "percentile",
    seed: int = DEFAULT_SEED,
) -> Estimate:
    """Bootstrap interval over batches for a scalar statistic of the batch mean.

    Parameters
    ----------
    batches : array_like, shape (n_batches, ...)
        Independent batch estimates (equal photon counts), stacked along axis 0.
    statistic : callable
        Maps the mean over batches (shape ``batches.shape[1:]``) to a float or an :class:`Estimate`.
    n_resamples : int
        Number of bootstrap replicates (default 1000).
    level : float
        Probability content of the interval (default 0.95).
    method : {"percentile", "basic"}
        Interval construction (see the module docstring).
    seed : int
        Seed of the resampling generator (default 0).

    Returns
    -------
    Estimate
        ``value`` = statistic of the full mean; interval and ``stderr`` from the replicates.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> e = bootstrap(rng.normal(10.0, 2.0, size=400), np.mean, n_resamples=500)
    >>> round(e.stderr, 1)  # the standard error of the mean, 2 / sqrt(400) = 0.1
    0.1
    """
    array = _as_batches(batches)
    value, reason = _scalar(statistic(array.mean(axis=0)))
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    reps = bootstrap_replicates(array, statistic, n_resamples=n_resamples, seed=seed)
    if reps.ndim != 1:
        raise ValueError(
            f"statistic returns shape {reps.shape[1:]}; bootstrap needs a scalar (see bootstrap_vector)"
        )
    return estimate_from_replicates(value, reps, n_batches=array.shape[0], level=level, method=method)


def bootstrap_vector(
    batches: ArrayLike,
    statistic: Callable[[NDArray[np.float64]], Any],
    *,
    n_resamples: int = DEFAULT_RESAMPLES,
    level: float = 0.95,
    method: BootstrapMethod = "percentile",
    seed: int = DEFAULT_SEED,
) -> tuple[Estimate, ...]:
    """Like :func:`bootstrap` for a statistic returning a 1-D sequence: one Estimate per component.

    Examples
    --------
    >>> rng = np.random.default_rng(2)
    >>> data = rng.normal([0.0, 5.0], [1.0, 3.0], size=(200, 2))
    >>> lo, hi = bootstrap_vector(data, lambda m: m, n_resamples=400)
    >>> round(lo.stderr, 2), round(hi.stderr, 1)  # 1 / sqrt(200) and 3 / sqrt(200)
    (0.07, 0.2)
    """
    array = _as_batches(batches)
    central = statistic(array.mean(axis=0))
    values = [_scalar(v) for v in central]
    reps = bootstrap_replicates(array, statistic, n_resamples=n_resamples, seed=seed)
    if reps.ndim != 2 or reps.shape[1] != len(values):
        raise ValueError(f"statistic returns shape {reps.shape[1:]}; bootstrap_vector needs a 1-D sequence")
    return tuple(
        estimate_from_replicates(
            v, reps[:, j], n_batches=array.shape[0], level=level, method=method, reason=r
        )
        for j, (v, r) in enumerate(values)
    )


def standard_error(
    batches: ArrayLike,
    statistic: Callable[[NDArray[np.float64]], Any] | None = None,
    *,
    level: float = 0.95,
) -> Estimate:
    """Statistic of the batch mean with the plain standard error across batches.

    ``stderr = std(statistic(batch_i), ddof=1) / sqrt(n)`` over the batches whose statistic is finite;
    the interval is ``value +- t * stderr`` with Student t at ``n - 1`` degrees of freedom. Without a
    statistic the batches must be scalars and the statistic is the identity (the mean).

    Examples
    --------
    >>> e = standard_error([1.0, 2.0, 3.0, 4.0])
    >>> e.value, round(e.stderr, 4)
    (2.5, 0.6455)
    """
    array = _as_batches(batches)
    if statistic is None:
        if array.ndim != 1:
            raise ValueError(f"batches has shape {array.shape}; without a statistic expected 1-D scalars")

        def statistic(m: NDArray[np.float64]) -> float:
            return float(m)

    value, reason = _scalar(statistic(array.mean(axis=0)))
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    per_batch = np.array([_scalar(statistic(b))[0] for b in array])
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


def jackknife(
    batches: ArrayLike,
    statistic: Callable[[NDArray[np.float64]], Any],
    *,
    level: float = 0.95,
    what: str = "jackknife replicates",
) -> Estimate:
    """Statistic of the batch mean with a delete-one jackknife interval over the batches.

    ``theta_i`` is the statistic of the mean of all batches but i; ``stderr = sqrt((n - 1) / n
    sum_i (theta_i - mean theta)^2)`` and the interval is ``value +- t * stderr`` with Student t at
    ``n - 1`` degrees of freedom. Every replicate is computed on a profile almost as clean as the
    combined one, so a nonlinear statistic's bias on one noisy batch does not enter its error. A
    statistic that returns an :class:`Estimate` keeps its note; ``what`` names the replicates in the
    reason of a NaN one.

    >>> e = jackknife([1.0, 2.0, 3.0, 4.0], lambda m: float(m))
    >>> e.value, round(e.stderr, 4)  # the mean's jackknife error is its plain standard error
    (2.5, 0.6455)
    """
    array = _as_batches(batches)
    n = array.shape[0]
    if n < 3:
        raise ValueError(f"batches has {n} batches; the jackknife needs >= 3")
    centre = statistic(array.mean(axis=0))
    value, reason = _scalar(centre)
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    replicates = np.array([_scalar(statistic(mean))[0] for mean in replicate_means(array)])
    note = centre.note if isinstance(centre, Estimate) else ""
    return jackknife_interval(value, replicates, level=level, what=what, note=note)


def jackknife_interval(
    value: float,
    replicates: ArrayLike,
    *,
    level: float = 0.95,
    what: str = "jackknife replicates",
    note: str = "",
) -> Estimate:
    """``value`` with the delete-one jackknife interval of its ``replicates`` (one per left-out batch).

    ``stderr = sqrt((n - 1) / n sum_i (theta_i - mean theta)^2)``, interval ``value +- t * stderr`` with
    Student t at ``n - 1`` degrees of freedom. A NaN replicate leaves the value without an interval,
    with a reason that counts them (``what`` names the replicates in it).

    >>> e = jackknife_interval(2.5, [2.0 + 2 / 3, 2.0 + 1 / 3, 3.0, 2.0])
    >>> round(e.stderr, 4)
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


def _check_interval_method(method: str) -> None:
    if method not in ("jackknife", "percentile", "basic"):
        raise ValueError(f"method = {method!r} is unknown; valid: 'jackknife', 'percentile', 'basic'")


def replicate_means(
    batches: NDArray[np.float64],
    method: IntervalMethod = "jackknife",
    n_resamples: int = DEFAULT_RESAMPLES,
    seed: int = DEFAULT_SEED,
) -> Iterator[NDArray[np.float64]]:
    """Yield the replicate means of the batches (axis 0): the mean of all batches but one for each
    batch (``"jackknife"``), else the mean of each of ``n_resamples`` bootstrap resamples.

    >>> [float(m) for m in replicate_means(np.array([1.0, 2.0, 3.0]))]
    [2.5, 2.0, 1.5]
    """
    _check_interval_method(method)
    if method == "jackknife":
        n = batches.shape[0]
        if n < 2:
            raise ValueError(f"batches has {n} batch; the jackknife needs >= 2")
        total = batches.sum(axis=0)
        for batch in batches:
            yield (total - batch) / (n - 1)
        return
    for idx in resample_indices(batches.shape[0], n_resamples, seed):
        yield batches[idx].mean(axis=0)


def replicate_stderr(replicates: ArrayLike, method: IntervalMethod = "jackknife") -> NDArray[np.float64]:
    """Standard error per component (axis 0 = replicates) from :func:`replicate_means`' replicates:
    ``sqrt((n - 1) / n sum (theta_i - mean)^2)`` for the jackknife (NaN if a replicate is NaN), the
    standard deviation of the finite replicates for the bootstrap (NaN below
    :data:`MIN_FINITE_SHARE` finite).

    >>> float(replicate_stderr(np.array([2.5, 2.0, 1.5])).round(4))
    0.5774
    """
    _check_interval_method(method)
    reps = np.asarray(replicates, dtype=np.float64)
    n = reps.shape[0]
    if method == "jackknife":
        return np.sqrt((n - 1) / n * np.sum((reps - reps.mean(axis=0)) ** 2, axis=0))
    enough = np.isfinite(reps).sum(axis=0) >= max(2, MIN_FINITE_SHARE * n)
    with np.errstate(invalid="ignore"):
        spread = np.nanstd(np.where(enough, reps, 0.0), axis=0, ddof=1)
    return np.where(enough, spread, np.nan)


def interval_from_replicates(
    value: float,
    replicates: ArrayLike,
    *,
    n_batches: int,
    level: float = 0.95,
    method: IntervalMethod = "jackknife",
    reason: str = "",
) -> Estimate:
    """An :class:`Estimate` from the replicates of one scalar statistic made by :func:`replicate_means`:
    :func:`jackknife_interval` for ``"jackknife"``, else :func:`estimate_from_replicates`.

    >>> e = interval_from_replicates(2.0, [2.5, 2.0, 1.5], n_batches=3)
    >>> e.method, round(e.stderr, 4)
    ('jackknife-t', 0.5774)
    """
    _check_interval_method(method)
    if method != "jackknife":
        return estimate_from_replicates(
            value, replicates, n_batches=n_batches, level=level, method=method, reason=reason
        )
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    return jackknife_interval(value, replicates, level=level)
