"""The shift s0 and factor k of the measured FWHM curve (the paper's 8/b shift and 2/3 factor).

**Shift and factor** (:func:`fit_shift_factor`). The Monte Carlo FWHM at distance ``S`` (mm) is
modelled as

    FWHM(S) = 2.35482 sqrt(k * w1^2(S - s0 / b)),    w1^2 = 0 where S - s0 / b <= 0,

with ``w1^2`` the *raw* eq. 1 variance (mm^2, no 2/3 factor), ``b`` the scattering coefficient (1/mm),
``s0`` the shift in mean free paths and ``k`` the variance factor. The paper's claims are s0 = 8 and
k = 2/3. The fit is weighted nonlinear least squares (``scipy.optimize.least_squares``, started from the
best point of a grid over s0 on which the optimal k has a closed form, so it does not depend on a
good initial guess).

*Default fit range*: distances from ``min_mfp`` = 10 mean free paths (``10 / b`` mm) to the largest
distance given. Below the shift (8 mfp expected) the model is identically zero while the measured
FWHM is a finite, binning-limited width of the first-scatter core: such points say nothing about k and
drag s0. Starting a little past the expected shift keeps only points where the model is non-zero and
still constrains s0 through the steep ``(S - s0/b)^1.5`` onset. Points with a NaN FWHM (profile not

Intervals from the covariance: :mod:`mspsf.validate.fit_common`. The jackknife intervals over seed
batches: :func:`with_refit_intervals` (called by :mod:`mspsf.validate.batched` and
:mod:`mspsf.validate.radial_analysis`).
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
    """The raw eq. 1 variance ``w1^2(S)`` (mm^2) as a function of path length S (mm), from mspsf.model.

    Imports :func:`mspsf.model.spread_variance_coefficients` lazily, with ``correction=1.0`` (the raw
    form; the fits measure the correction factor k themselves) and ``form="paper"``.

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
    """``2.35482 sqrt(k w1^2(S - s0 / b))`` in mm, zero where ``S - s0 / b <= 0``.

    Parameters
    ----------
    distance : array_like
        Path lengths S from the entry face, mm.
    s0 : float
        Shift in mean free paths.
    k : float
        Factor on the raw variance.
    scattering : float
        b in 1/mm.
    w1_squared : callable
        Raw eq. 1 variance w1^2(S) in mm^2 for S > 0 mm.

    Examples
    --------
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
    """Result of :func:`fit_shift_factor` for one scattering coefficient.

    Attributes
    ----------
    s0 : Estimate
        Shift in mean free paths, covariance interval.
    k : Estimate
        Factor on the raw eq. 1 variance (dimensionless), covariance interval.
    s0_interval, k_interval : Estimate
        The same values with intervals over seed batches, the delete-one jackknife by default (NaN with a
        reason when not computed).
    scattering : float
        b in 1/mm.
    fit_range : tuple of float
        (low, high) distances in mm that were eligible.
    fit_range_reason : str
        Why this range.
    distance, fwhm, fwhm_err : ndarray
        The points fitted (mm); ``fwhm_err`` is None for an unweighted fit.
    n_points, dof : int
        Points fitted and degrees of freedom.
    chi2 : float
        Weighted sum of squared residuals at the optimum (mm^2 if unweighted).
    correlation : float
        Correlation of s0 and k from the covariance.
    reason, note : str
        Why the fit failed (empty if it worked); non-fatal remarks.
    """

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
        """This fit with its batch intervals left out (one batch, no replicates): ``s0_interval`` and
        ``k_interval`` carry the values and the fit's own reason, else ``reason``."""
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
        """``{"s0[b=...]": ..., "k[b=...]": ...}`` for :func:`mspsf.validate.reference_file.check`.

        ``interval="batches"`` gives the intervals over seed batches where they were computed (a
        value without one, with its reason, where they failed: the covariance interval would claim a
        precision the batches did not show); ``"covariance"`` the fit's covariance intervals (a fit
        without batches).
        """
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
    """Fit the shift s0 (mean free paths) and factor k of ``FWHM = 2.35482 sqrt(k w1^2(S - s0/b))``.

    Parameters
    ----------
    distance : array_like, shape (n,)
        Distances S from the entry face, mm.
    fwhm : array_like, shape (n,)
        Measured FWHM, mm (NaN where not measured; such points are dropped).
    fwhm_err : array_like, shape (n,), optional
        Standard errors of ``fwhm`` (mm); weights ``1 / fwhm_err^2``. Points with a non-finite or
        non-positive error are dropped.
    scattering : float
        b in 1/mm.
    w1_squared : callable
        Raw eq. 1 variance ``w1^2(S)`` in mm^2 (S in mm), e.g. :func:`raw_spread_variance`.
    fit_range : (float, float), optional
        Eligible distances in mm. Default: ``options.min_mfp / b`` to the largest distance (module
        docstring).
    options : SlabOptions or RadialOptions
        ``min_mfp`` (the default range's start in mean free paths, default 10) and ``level`` (the
        intervals' probability content, default 0.95).

    Returns
    -------
    ShiftFactorFit
        NaN estimates with a reason when fewer than 3 points are usable or the fit fails.

    Examples
    --------
    >>> b, theta2 = 0.2, 0.24
    >>> w1sq = lambda s: b * theta2 * s**3 / 16  # raw eq. 1 without absorption, mm^2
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
    """``fit`` (the s0/k fit of the combined batches' widths) with the delete-one jackknife intervals
    of its refits: :func:`fit_shift_factor` repeated on each row of ``replicates`` (the widths of one
    delete-one replicate at ``distance``, mm) with the same errors, b, w1^2, fit range and ``options``;
    ``note`` goes to :func:`mspsf.validate.jackknife.jackknife_interval`."""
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
