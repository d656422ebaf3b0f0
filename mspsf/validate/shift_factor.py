"""The shift s0 and factor k of the measured FWHM curve (the paper's 8/b shift and 2/3 factor).

:func:`fit_shift_factor` fits ``FWHM(S) = 2.35482 sqrt(k w1^2(S - s0 / b))`` (S in mm, b in 1/mm, s0 in
mean free paths, k in 1; ``w1^2`` (mm^2) the raw Premoze et al. 2004 eq. 1 variance, no 2/3 factor);
:func:`with_refit_intervals` adds jackknife intervals over seed batches. Range, start: ``docs/estimators.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize

from mspsf.validate.estimate import Estimate
from mspsf.validate.fit_common import (
    MIN_POINTS,
    check_positive,
    check_range,
    check_series,
    covariance_estimates,
    not_computed,
    uses_batch_intervals,
)
from mspsf.validate.half_maximum import GAUSSIAN_FWHM
from mspsf.validate.jackknife import jackknife_interval
from mspsf.validate.options import FitSettings, SlabOptions
from mspsf.validate.quantities import S0, K, quantity_name

__all__ = [
    "ShiftFactorFit",
    "W1Squared",
    "fit_shift_factor",
    "fwhm_model",
    "raw_spread_variance",
    "with_refit_intervals",
]

W1Squared = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""The raw eq. 1 variance as a function of path length: mm -> mm^2."""

GRID_POINTS = 200
"""Points of the s0 grid (from -20 mfp to b * max(S)) that starts the shift/factor fit."""


def raw_spread_variance(absorption: float, scattering: float, theta2: float) -> W1Squared:
    """The raw eq. 1 variance ``w1^2(S)`` (mm^2, S in mm) for a, b (1/mm) and ``theta2`` <theta^2> (rad^2):
    :func:`mspsf.model.spread_variance_coefficients` with ``correction=1.0`` and ``form="paper"``.

    >>> w1sq = raw_spread_variance(0.0, 0.5, 0.2)  # a = 0: b <theta^2> S^3 / 16
    >>> float(w1sq(np.array([10.0]))[0])
    6.25
    """
    from mspsf.model import spread_variance_coefficients

    def w1_squared(path: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(
            spread_variance_coefficients(path, absorption, scattering, theta2, correction=1.0, form="paper"),
            dtype=np.float64,
        )

    return w1_squared


def fwhm_model(
    distance: ArrayLike, s0: float, k: float, *, scattering: float, w1_squared: W1Squared
) -> NDArray[np.float64]:
    """``2.35482 sqrt(k w1^2(S - s0 / b))`` in mm at path lengths ``distance`` S (mm), zero where
    ``S <= s0 / b``; s0 in mean free paths, k in 1, ``scattering`` b in 1/mm, ``w1_squared`` mm -> mm^2.

    >>> w1sq = lambda s: 0.1 * s**3 / 16  # b <theta^2> = 0.1 /mm, no absorption
    >>> fwhm_model([10.0, 50.0], 8.0, 2 / 3, scattering=0.4, w1_squared=w1sq).round(3)
    array([ 0.   , 24.977])
    """
    s = np.asarray(distance, dtype=np.float64)
    shifted = s - s0 / scattering
    out = np.zeros_like(shifted)
    positive = shifted > 0
    if np.any(positive):
        out[positive] = GAUSSIAN_FWHM * np.sqrt(
            k * np.asarray(w1_squared(shifted[positive]), dtype=np.float64)
        )
    return out


@dataclass(frozen=True, eq=False)
class ShiftFactorFit:
    """Result of :func:`fit_shift_factor` for one b (``scattering``, 1/mm): ``s0`` (mean free paths) and
    ``k`` (1) with covariance intervals; ``s0_interval``, ``k_interval`` with intervals over seed batches
    (NaN with a reason if not computed); ``fit_range`` (mm, eligible) and its reason; ``distance``,
    ``fwhm``, ``fwhm_err`` (mm; err None if unweighted) the points fitted; ``chi2`` weighted (mm^2 if
    unweighted); ``correlation`` of s0 and k; ``reason`` why it failed (else empty), ``note``."""

    s0: Estimate
    k: Estimate
    scattering: float
    fit_range: tuple[float, float]
    fit_range_reason: str
    distance: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    fwhm: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    fwhm_err: NDArray[np.float64] | None = None
    n_points: int = 0
    dof: int = 0
    chi2: float = math.nan
    correlation: float = math.nan
    s0_interval: Estimate = field(default_factory=not_computed)
    k_interval: Estimate = field(default_factory=not_computed)
    reason: str = ""
    note: str = ""
    w1_squared: W1Squared | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        return self.s0.ok and self.k.ok

    @property
    def reduced_chi2(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else math.nan

    @property
    def shift_mm(self) -> float:
        """The shift in mm, s0 / b."""
        return self.s0.value / self.scattering

    def without_batch_intervals(self, reason: str) -> ShiftFactorFit:
        """This fit without batch intervals: the values, with the fit's reason (else ``reason``)."""
        why = self.reason or reason
        return replace(
            self,
            s0_interval=Estimate(self.s0.value, reason=why),
            k_interval=Estimate(self.k.value, reason=why),
        )

    def predict(self, distance: ArrayLike) -> NDArray[np.float64]:
        """The fitted FWHM curve at ``distance`` (mm), in mm."""
        if self.w1_squared is None or not self.ok:
            return np.full(np.shape(distance), np.nan)
        return fwhm_model(
            distance, self.s0.value, self.k.value, scattering=self.scattering, w1_squared=self.w1_squared
        )

    def quantities(self, interval: str = "batches") -> dict[str, Estimate]:
        """``{"s0[b=...]": ..., "k[b=...]": ...}`` for :func:`mspsf.validate.reference_file.check`: the
        batch intervals (where they failed, no interval and their reason); ``"covariance"``: the fit's own."""
        batched = uses_batch_intervals(interval, self.s0_interval)
        s0 = self.s0_interval if batched else self.s0
        k = self.k_interval if batched else self.k
        return {quantity_name(S0, b=self.scattering): s0, quantity_name(K, b=self.scattering): k}


def fit_shift_factor(
    distance: ArrayLike,
    fwhm: ArrayLike,
    fwhm_err: ArrayLike | None = None,
    *,
    scattering: float,
    w1_squared: W1Squared,
    fit_range: tuple[float, float] | None = None,
    options: FitSettings = SlabOptions(),
) -> ShiftFactorFit:
    """Fit the shift s0 (mean free paths) and factor k (1) of ``FWHM = 2.35482 sqrt(k w1^2(S - s0/b))``.

    ``distance`` S, ``fwhm``, ``fwhm_err`` (mm; weights 1/err^2; NaN points dropped, counted in ``note``);
    ``scattering`` b (1/mm); ``w1_squared`` mm -> mm^2; ``fit_range`` (mm), default ``options.min_mfp / b``
    to the largest S. NaN estimates with a reason when fewer than 3 points are usable or the fit fails;
    ValueError for a non-positive b or mismatched shapes.

    >>> b, w1sq = 0.2, lambda s: 0.2 * 0.24 * s**3 / 16  # raw eq. 1 without absorption, mm^2
    >>> S = np.linspace(60.0, 180.0, 13)
    >>> y = fwhm_model(S, 8.0, 2 / 3, scattering=b, w1_squared=w1sq)
    >>> fit = fit_shift_factor(S, y, 0.01 * y, scattering=b, w1_squared=w1sq)
    >>> round(fit.s0.value, 3), round(fit.k.value, 4), fit.fit_range
    (8.0, 0.6667, (50.0, 180.0))
    >>> fit_shift_factor(S[:2], y[:2], scattering=b, w1_squared=w1sq).reason[:15]
    'too few points:'
    """
    b = check_positive("scattering", scattering)
    s = check_series("distance", distance, None)
    y = check_series("fwhm", fwhm, s)
    err = None if fwhm_err is None else check_series("fwhm_err", fwhm_err, s)
    w1, min_mfp, level = w1_squared, options.min_mfp, options.level
    if fit_range is None:
        finite_s = s[np.isfinite(s)]
        hi = float(finite_s.max()) if finite_s.size else math.nan
        lo = check_positive("min_mfp", min_mfp) / b
        rng = (lo, hi)
        range_reason = (
            f"default: from {min_mfp:g} mean free paths ({lo:.4g} mm, past the expected 8/b shift, where "
            "the model is non-zero) to the largest distance"
        )
    else:
        rng = check_range(fit_range)
        range_reason = "given by the caller"
    lo, hi = rng
    in_range = np.isfinite(s) & (s >= lo) & (s <= hi)
    usable = in_range & np.isfinite(y) & (y >= 0)
    if err is not None:
        usable &= np.isfinite(err) & (err > 0)
    dropped = int(in_range.sum() - usable.sum())
    note = f"{dropped} distances in the fit range had no usable FWHM and were dropped" if dropped else ""
    n = int(usable.sum())

    def failed(reason: str) -> ShiftFactorFit:
        return ShiftFactorFit(
            Estimate.failed(reason),
            Estimate.failed(reason),
            b,
            rng,
            range_reason,
            s[usable],
            y[usable],
            None if err is None else err[usable],
            n_points=n,
            s0_interval=Estimate.failed(reason),
            k_interval=Estimate.failed(reason),
            reason=reason,
            note=note,
            w1_squared=w1,
        )

    if not math.isfinite(hi) or hi <= lo:
        return failed(f"fit range [{lo:.4g}, {hi:.4g}] mm is empty (distances end before {min_mfp:g} mfp)")
    if n < MIN_POINTS:
        return failed(
            f"too few points: {n} distances with a usable FWHM in the fit range [{lo:.4g}, {hi:.4g}] mm; "
            f"need >= {MIN_POINTS}"
        )
    sf, yf = s[usable], y[usable]
    ef = err[usable] if err is not None else np.ones_like(yf)
    weights = 1.0 / ef**2

    # Grid over s0: for fixed s0 the model is sqrt(k) * shape(S; s0), linear in sqrt(k), so the best k
    # has a closed form; the best grid point starts the nonlinear fit.
    s0_max = b * float(sf.max())
    grid = np.unique(np.concatenate([np.linspace(-20.0, s0_max, GRID_POINTS + 1)[:-1], [8.0]]))
    grid = grid[grid < s0_max]  # the starting point must be feasible
    shifted = sf[np.newaxis, :] - grid[:, np.newaxis] / b
    shapes = np.zeros_like(shifted)
    positive = shifted > 0
    if np.any(positive):
        shapes[positive] = GAUSSIAN_FWHM * np.sqrt(np.asarray(w1(shifted[positive]), dtype=np.float64))
    if not np.all(np.isfinite(shapes)):
        return failed(
            f"w1_squared returned non-finite values for distances in [{sf.min():g}, {sf.max():g}] mm"
        )
    denom = shapes**2 @ weights
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(denom > 0, np.clip((shapes * yf) @ weights / denom, 0.0, None), 0.0)
    cost = ((yf - q[:, np.newaxis] * shapes) ** 2) @ weights
    cost[denom <= 0] = np.inf
    i_best = int(np.argmin(cost))
    if not math.isfinite(cost[i_best]):
        return failed("model is zero at every fitted distance for every shift tried")
    best = (float(cost[i_best]), float(grid[i_best]), float(q[i_best] ** 2))

    def residuals(theta: NDArray[np.float64]) -> NDArray[np.float64]:
        return (fwhm_model(sf, theta[0], theta[1], scattering=b, w1_squared=w1) - yf) / ef

    x0 = np.array([best[1], max(best[2], 1e-6)])
    try:
        result = optimize.least_squares(
            residuals,
            x0,
            jac="3-point",
            bounds=([-np.inf, 1e-12], [s0_max, np.inf]),
            x_scale=np.array([1.0, max(x0[1], 1e-3)]),
            method="trf",
        )
    except (ValueError, FloatingPointError) as exc:
        return failed(f"least squares failed: {exc}")
    if not result.success or not np.all(np.isfinite(result.x)):
        return failed(f"least squares did not converge: {result.message}")
    dof = n - 2
    chi2 = float(np.sum(result.fun**2))
    estimates, corr, cov_reason = covariance_estimates(
        result.jac, chi2, dof, err is not None, result.x, level
    )
    return ShiftFactorFit(
        estimates[0],
        estimates[1],
        b,
        rng,
        range_reason,
        sf,
        yf,
        None if err is None else ef,
        n_points=n,
        dof=dof,
        chi2=chi2,
        correlation=corr,
        reason=cov_reason,
        note=note,
        w1_squared=w1,
    )


def with_refit_intervals(
    fit: ShiftFactorFit,
    distance: ArrayLike,
    replicates: ArrayLike,
    fwhm_err: ArrayLike | None,
    *,
    note: str = "",
    options: FitSettings = SlabOptions(),
) -> ShiftFactorFit:
    """``fit`` with the jackknife intervals of its refits: :func:`fit_shift_factor` on each row of
    ``replicates`` (a replicate's widths at ``distance``, mm), with ``fwhm_err`` and fit's b, w1^2, range."""
    settings = {"scattering": fit.scattering, "w1_squared": fit.w1_squared, "fit_range": fit.fit_range}
    refits = [fit_shift_factor(distance, row, fwhm_err, options=options, **settings) for row in replicates]
    level = options.level
    return replace(
        fit,
        s0_interval=jackknife_interval(
            fit.s0.value, [f.s0.value for f in refits], level=level, what="leave-one-out refits", note=note
        ),
        k_interval=jackknife_interval(
            fit.k.value, [f.k.value for f in refits], level=level, what="leave-one-out refits", note=note
        ),
    )
