"""The bootstrap over seed batches, kept to compare with the analysis' jackknife.

The bootstrap resamples the *batches* with replacement (not bins or photons, which are correlated
within a batch), recomputes the mean and then the statistic, and reads the interval off the
replicates:

* ``"percentile"``: ``[q_(1-level)/2, q_(1+level)/2]`` of the replicates;
* ``"basic"``: ``[2 theta - q_(1+level)/2, 2 theta - q_(1-level)/2]`` (reflects a skewed bias).

``stderr`` is the standard deviation of the replicates. With few batches the bootstrap spread is low
by ``sqrt((n - 1) / n)`` and its tails are coarse; a note says so below 10 batches. The generator is
``numpy.random.default_rng(seed)`` with a fixed default seed, so intervals are reproducible. The
analysis uses the delete-one jackknife (:mod:`mspsf.validate.jackknife`): with 8 batches the
percentile bootstrap covered the truth in only 86-90 % of cases where the jackknife covered 95 %
(``benchmarks/radial_width_accuracy.py``, ``docs/validation.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.estimate import Estimate
from mspsf.validate.jackknife import as_batches, as_scalar

__all__ = ["bootstrap", "bootstrap_replicates", "estimate_from_replicates", "resample_indices"]

BootstrapMethod = Literal["percentile", "basic"]
DEFAULT_RESAMPLES = 1000
DEFAULT_SEED = 0
MIN_FINITE_SHARE = 0.9
"""Below this share of finite replicates the interval is NaN (dropping failures would bias it)."""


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
    array = as_batches(batches)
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
    array = as_batches(batches)
    value, reason = as_scalar(statistic(array.mean(axis=0)))
    if not math.isfinite(value):
        return Estimate.failed(reason or "statistic is NaN on the combined estimate")
    reps = bootstrap_replicates(array, statistic, n_resamples=n_resamples, seed=seed)
    if reps.ndim != 1:
        raise ValueError(
            f"statistic returns shape {reps.shape[1:]}; bootstrap needs a scalar (see bootstrap_vector)"
        )
    return estimate_from_replicates(value, reps, n_batches=array.shape[0], level=level, method=method)
