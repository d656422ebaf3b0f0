"""Input checks and covariance intervals shared by the s0/k (:mod:`~mspsf.validate.shift_factor`) and
c_eff (:mod:`~mspsf.validate.attenuation`) fits; lengths in mm. Intervals are ``value +- t stderr``, t at
``n - 2`` dof, from ``(J^T W J)^-1`` scaled by ``max(1, chi2 / dof)`` when weighted (a poor fit widens
them, never narrows), by ``chi2 / dof`` when unweighted.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.estimate import Estimate, t_quantile

__all__ = [
    "MIN_POINTS",
    "NOT_COMPUTED",
    "check_positive",
    "check_range",
    "check_series",
    "covariance_estimates",
    "empty_range",
    "not_computed",
    "uses_batch_intervals",
]

MIN_POINTS = 3
"""Fewest points for a two-parameter fit (one degree of freedom)."""
NOT_COMPUTED = "not computed (no batches given)"
"""Reason of a batch interval that was not computed."""


def not_computed(reason: str = NOT_COMPUTED) -> Estimate:
    """A NaN estimate with ``reason`` (the default of the fits' batch-interval fields)."""
    return Estimate.failed(reason)


def uses_batch_intervals(interval: str, batch_estimate: Estimate) -> bool:
    """Whether ``quantities(interval)`` reports batch intervals: for ``"batches"`` when computed (even if
    failed, never replaced by the covariance's), never for ``"covariance"``; ValueError for others.

    >>> uses_batch_intervals("batches", not_computed()), uses_batch_intervals("covariance", Estimate(1.0))
    (False, False)
    """
    if interval not in ("batches", "covariance"):
        raise ValueError(f"interval = {interval!r} is unknown; valid: 'batches', 'covariance'")
    return interval == "batches" and batch_estimate.reason != NOT_COMPUTED


def check_positive(name: str, value: float) -> float:
    number = float(value)
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{name} = {value!r} is not valid; expected a finite value > 0")
    return number


def check_series(name: str, values: ArrayLike, like: NDArray[np.float64] | None) -> NDArray[np.float64]:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise ValueError(f"{name} has shape {array.shape}; expected a 1-D array")
    if like is not None and array.shape != like.shape:
        raise ValueError(f"{name} has shape {array.shape}; expected the shape of distance, {like.shape}")
    return array


def check_range(fit_range: tuple[float, float]) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in fit_range)
    except (TypeError, ValueError):
        raise ValueError(f"fit_range = {fit_range!r} is not valid; expected (low, high) in mm") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"fit_range = {fit_range!r} is not valid; expected finite low < high in mm")
    return lo, hi


def empty_range(fit_range: tuple[float, float]) -> bool:
    """True for a range of two finite numbers with low >= high (one that holds no distance)."""
    try:
        lo, hi = (float(v) for v in fit_range)
    except (TypeError, ValueError):
        return False
    return math.isfinite(lo) and math.isfinite(hi) and lo >= hi


def covariance_estimates(
    jac: NDArray[np.float64], chi2: float, dof: int, weighted: bool, values: NDArray[np.float64], level: float
) -> tuple[list[Estimate], float, str]:
    """(estimates, correlation, reason) of the parameters from the weighted residuals' Jacobian at the
    optimum; a singular covariance gives estimates without intervals, NaN correlation and the reason."""
    scale = max(1.0, chi2 / dof) if weighted else chi2 / dof
    jtj = jac.T @ jac
    try:
        if not np.all(np.isfinite(jtj)) or np.linalg.cond(jtj) > 1e14:
            raise np.linalg.LinAlgError("ill-conditioned")
        cov = np.linalg.inv(jtj) * scale
    except np.linalg.LinAlgError:
        reason = "covariance is singular: the points do not constrain both parameters"
        return [Estimate(v, reason=reason) for v in values], math.nan, reason
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    t = t_quantile(level, dof)
    estimates = [
        Estimate(v, v - t * s, v + t * s, stderr=s, level=level, method="covariance")
        for v, s in zip(values, se, strict=True)
    ]
    corr = float(cov[0, 1] / (se[0] * se[1])) if se[0] > 0 and se[1] > 0 else math.nan
    return estimates, corr, ""
