"""Fits that turn measured widths and axial attenuation into the paper's numbers.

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
resolved, or wider than the tally) are dropped and counted in ``note``.

**Effective attenuation** (:func:`fit_attenuation`). A log-linear fit ``log E(x) = const - c_eff x``
of the axial energy density. *Default fit range*: from ``start`` = 3 mean free paths (``3 / c`` mm),
where the uncollided beam has fallen to e^-3 = 5 % of the launched power (before it, the axial tally
changes slope from c towards c_eff and one exponential does not describe it), to the last point before
E falls ``decades`` = 3 decades below E(start), or before the first non-positive or NaN value (no
signal left). The paper reports Beer-Lambert-like decay "for several orders of magnitude" with
c_eff ~ 0.45 c for the densest medium.

*Intervals from the covariance*: ``value +- t * stderr`` with Student t at ``n - 2`` degrees of freedom.
With standard errors given, the covariance is ``(J^T W J)^-1`` scaled by ``max(1, chi2 / dof)`` (a
model that does not fit as well as the errors say widens the interval, never narrows it); without
them it is scaled by ``chi2 / dof`` (unweighted least squares). Bootstrap intervals over seed batches
are added by :mod:`mspsf.validate.batched`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize

from mspsf.validate.estimate import Estimate, t_quantile
from mspsf.validate.quantities import C_EFF, C_EFF_RATIO, S0, K, quantity_name
from mspsf.validate.widths import GAUSSIAN_FWHM

__all__ = [
    "DEFAULT_DECADES",
    "DEFAULT_MIN_MFP",
    "DEFAULT_START_MFP",
    "AttenuationFit",
    "ShiftFactorFit",
    "attenuation_range",
    "fit_attenuation",
    "fit_shift_factor",
    "fwhm_model",
    "raw_spread_variance",
]

W1Squared = Callable[[NDArray[np.float64]], NDArray[np.float64]]

DEFAULT_MIN_MFP = 10.0
"""Default start of the shift/factor fit range, in mean free paths (1/b)."""
DEFAULT_START_MFP = 3.0
"""Default start of the attenuation fit range, in mean free paths (1/c)."""
DEFAULT_DECADES = 3.0
"""Default extent of the attenuation fit range, in decades of E below E(start)."""
MIN_POINTS = 3
"""Fewest points for a two-parameter fit (one degree of freedom)."""
GRID_POINTS = 200
"""Points of the s0 grid (from -20 mfp to b * max(S)) that starts the shift/factor fit."""

_NOT_COMPUTED = "not computed (no batches given)"


def _failed_default(reason: str = _NOT_COMPUTED) -> Estimate:
    return Estimate.failed(reason)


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


def _resolve_w1(
    w1_squared: W1Squared | None, absorption: float | None, scattering: float, theta2: float | None
) -> W1Squared:
    if w1_squared is not None:
        return w1_squared
    if absorption is None or theta2 is None:
        raise ValueError(
            "w1_squared is None and absorption/theta2 are not both given; pass w1_squared(S) (mm^2) "
            "or absorption (1/mm) and theta2 (the mean square scattering angle)"
        )
    return raw_spread_variance(absorption, scattering, theta2)


def _check_positive(name: str, value: float) -> float:
    number = float(value)
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{name} = {value!r} is not valid; expected a finite value > 0")
    return number


def _check_series(name: str, values: ArrayLike, like: NDArray[np.float64] | None) -> NDArray[np.float64]:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise ValueError(f"{name} has shape {array.shape}; expected a 1-D array")
    if like is not None and array.shape != like.shape:
        raise ValueError(f"{name} has shape {array.shape}; expected the shape of distance, {like.shape}")
    return array


def _check_range(fit_range: tuple[float, float]) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in fit_range)
    except (TypeError, ValueError):
        raise ValueError(f"fit_range = {fit_range!r} is not valid; expected (low, high) in mm") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"fit_range = {fit_range!r} is not valid; expected finite low < high in mm")
    return lo, hi


def _empty_range(fit_range: tuple[float, float]) -> bool:
    """True for a range of two finite numbers with low >= high (one that holds no distance)."""
    try:
        lo, hi = (float(v) for v in fit_range)
    except (TypeError, ValueError):
        return False
    return math.isfinite(lo) and math.isfinite(hi) and lo >= hi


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
    s0_bootstrap, k_bootstrap : Estimate
        The same values with bootstrap intervals over seed batches (NaN with a reason when not computed).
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
    s0_bootstrap: Estimate = field(default_factory=_failed_default)
    k_bootstrap: Estimate = field(default_factory=_failed_default)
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

    def predict(self, distance: ArrayLike) -> NDArray[np.float64]:
        """The fitted FWHM curve at ``distance`` (mm), in mm."""
        if self.w1_squared is None or not self.ok:
            return np.full(np.shape(distance), np.nan)
        return fwhm_model(
            distance, self.s0.value, self.k.value, scattering=self.scattering, w1_squared=self.w1_squared
        )

    def quantities(self, interval: str = "bootstrap") -> dict[str, Estimate]:
        """``{"s0[b=...]": ..., "k[b=...]": ...}`` for :func:`mspsf.validate.tolerances.check`.

        ``interval="bootstrap"`` uses the bootstrap intervals where they exist, else the covariance
        ones; ``"covariance"`` always the covariance ones.
        """
        if interval not in ("bootstrap", "covariance"):
            raise ValueError(f"interval = {interval!r} is unknown; valid: 'bootstrap', 'covariance'")
        use_boot = interval == "bootstrap"
        s0 = self.s0_bootstrap if use_boot and self.s0_bootstrap.has_interval else self.s0
        k = self.k_bootstrap if use_boot and self.k_bootstrap.has_interval else self.k
        return {quantity_name(S0, b=self.scattering): s0, quantity_name(K, b=self.scattering): k}


def _covariance_estimates(
    jac: NDArray[np.float64], chi2: float, dof: int, weighted: bool, values: NDArray[np.float64], level: float
) -> tuple[list[Estimate], float, str]:
    """Estimates of the parameters from the Jacobian of the weighted residuals at the optimum."""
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


def fit_shift_factor(
    distance: ArrayLike,
    fwhm: ArrayLike,
    fwhm_err: ArrayLike | None = None,
    *,
    scattering: float,
    w1_squared: W1Squared | None = None,
    absorption: float | None = None,
    theta2: float | None = None,
    fit_range: tuple[float, float] | None = None,
    min_mfp: float = DEFAULT_MIN_MFP,
    level: float = 0.95,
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
    w1_squared : callable, optional
        Raw eq. 1 variance ``w1^2(S)`` in mm^2 (S in mm). Default: from ``mspsf.model`` with
        ``absorption`` and ``theta2``.
    absorption : float, optional
        a in 1/mm (only without ``w1_squared``).
    theta2 : float, optional
        Mean square scattering angle <theta^2> (only without ``w1_squared``).
    fit_range : (float, float), optional
        Eligible distances in mm. Default: ``min_mfp / b`` to the largest distance (module docstring).
    min_mfp : float
        Start of the default range in mean free paths (default 10).
    level : float
        Probability content of the intervals (default 0.95).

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
    b = _check_positive("scattering", scattering)
    s = _check_series("distance", distance, None)
    y = _check_series("fwhm", fwhm, s)
    err = None if fwhm_err is None else _check_series("fwhm_err", fwhm_err, s)
    w1 = _resolve_w1(w1_squared, absorption, b, theta2)
    if fit_range is None:
        finite_s = s[np.isfinite(s)]
        hi = float(finite_s.max()) if finite_s.size else math.nan
        lo = _check_positive("min_mfp", min_mfp) / b
        rng = (lo, hi)
        range_reason = (
            f"default: from {min_mfp:g} mean free paths ({lo:.4g} mm, past the expected 8/b shift, where "
            "the model is non-zero) to the largest distance"
        )
    else:
        rng = _check_range(fit_range)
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
            s0_bootstrap=Estimate.failed(reason),
            k_bootstrap=Estimate.failed(reason),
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
    estimates, corr, cov_reason = _covariance_estimates(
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


@dataclass(frozen=True, eq=False)
class AttenuationFit:
    """Result of :func:`fit_attenuation`.

    Attributes
    ----------
    c_eff : Estimate
        Effective attenuation coefficient, 1/mm (covariance interval).
    ratio : Estimate
        c_eff / c (dimensionless).
    c_eff_bootstrap, ratio_bootstrap : Estimate
        Same values with bootstrap intervals over batches (NaN with a reason when not computed).
    extinction : float
        c = a + b in 1/mm.
    scattering : float
        b in 1/mm (NaN when not given; used to name the quantities).
    log_amplitude : float
        The fitted ``const`` (log of E extrapolated to x = 0).
    fit_range : tuple of float
        First and last distance fitted, mm.
    fit_range_reason : str
        Why this range.
    n_points, dof : int
    chi2 : float
    reason, note : str
    """

    c_eff: Estimate
    ratio: Estimate
    extinction: float
    fit_range: tuple[float, float]
    fit_range_reason: str
    scattering: float = math.nan
    log_amplitude: float = math.nan
    n_points: int = 0
    dof: int = 0
    chi2: float = math.nan
    c_eff_bootstrap: Estimate = field(default_factory=_failed_default)
    ratio_bootstrap: Estimate = field(default_factory=_failed_default)
    reason: str = ""
    note: str = ""

    @property
    def ok(self) -> bool:
        return self.c_eff.ok

    def predict(self, distance: ArrayLike) -> NDArray[np.float64]:
        """The fitted ``exp(const - c_eff x)`` at ``distance`` (mm)."""
        return np.exp(self.log_amplitude - self.c_eff.value * np.asarray(distance, dtype=np.float64))

    def quantities(self, interval: str = "bootstrap") -> dict[str, Estimate]:
        """``{"c_eff[b=...]": ..., "c_eff_over_c[b=...]": ...}`` (labelled by c when b is unknown)."""
        if interval not in ("bootstrap", "covariance"):
            raise ValueError(f"interval = {interval!r} is unknown; valid: 'bootstrap', 'covariance'")
        use_boot = interval == "bootstrap"
        c_eff = self.c_eff_bootstrap if use_boot and self.c_eff_bootstrap.has_interval else self.c_eff
        ratio = self.ratio_bootstrap if use_boot and self.ratio_bootstrap.has_interval else self.ratio
        labels = {"b": self.scattering} if math.isfinite(self.scattering) else {"c": self.extinction}
        return {quantity_name(C_EFF, **labels): c_eff, quantity_name(C_EFF_RATIO, **labels): ratio}


def attenuation_range(
    distance: NDArray[np.float64],
    energy: NDArray[np.float64],
    *,
    extinction: float,
    start: float | None = None,
    decades: float = DEFAULT_DECADES,
) -> tuple[NDArray[np.bool_], str]:
    """The default attenuation fit range as a mask over ``distance``, with its description.

    From the first distance >= ``start`` (default 3 / c mm) with a positive E, through the last point
    before E falls ``decades`` below that value or stops being positive and finite.

    >>> x = np.arange(0.5, 50.0)
    >>> mask, why = attenuation_range(x, np.exp(-0.5 * x), extinction=0.5, decades=2.0)
    >>> x[mask][[0, -1]], why.split(" (")[0]
    (array([ 6.5, 15.5]), 'from 3 mean free paths')
    """
    c = _check_positive("extinction", extinction)
    dec = _check_positive("decades", decades)
    if start is None:
        start = DEFAULT_START_MFP / c
        start_text = (
            f"{DEFAULT_START_MFP:g} mean free paths ({start:.4g} mm, past the uncollided-dominated entry)"
        )
    else:
        start = float(start)
        start_text = f"{start:.4g} mm (given)"
    mask = np.zeros(distance.shape, dtype=bool)
    order = np.argsort(distance)
    candidates = [i for i in order if distance[i] >= start and np.isfinite(energy[i]) and energy[i] > 0]
    reason = f"from {start_text} to where E falls {dec:g} decades below E(start) or stops being positive"
    if not candidates:
        return mask, reason
    first = candidates[0]
    floor = energy[first] * 10.0 ** (-dec)
    for i in order[np.searchsorted(distance[order], distance[first]) :]:
        if not (np.isfinite(energy[i]) and energy[i] > 0 and energy[i] >= floor):
            break
        mask[i] = True
    return mask, reason


def fit_attenuation(
    distance: ArrayLike,
    energy: ArrayLike,
    energy_err: ArrayLike | None = None,
    *,
    extinction: float,
    scattering: float | None = None,
    start: float | None = None,
    decades: float = DEFAULT_DECADES,
    fit_range: tuple[float, float] | None = None,
    level: float = 0.95,
) -> AttenuationFit:
    """Fit ``log E(x) = const - c_eff x`` to the axial energy density (or fluence) E.

    Parameters
    ----------
    distance : array_like, shape (n,)
        Distances x along the beam, mm.
    energy : array_like, shape (n,)
        Axial energy density or fluence (any unit; only its logarithmic slope matters).
    energy_err : array_like, shape (n,), optional
        Standard errors of ``energy``; the log fit is weighted by ``(E / err)^2``.
    extinction : float
        c = a + b in 1/mm (for the default range and the ratio c_eff / c).
    scattering : float, optional
        b in 1/mm, used only to name the quantities.
    start : float, optional
        Start of the default range in mm (default ``3 / c``).
    decades : float
        Extent of the default range in decades below E(start) (default 3).
    fit_range : (float, float), optional
        Explicit (low, high) in mm instead of the start/decades rule; non-positive E there is dropped.
    level : float
        Probability content of the intervals.

    Returns
    -------
    AttenuationFit
        NaN estimates with a reason when fewer than 3 points are usable.

    Examples
    --------
    >>> x = np.arange(0.0, 100.0, 1.0)
    >>> fit = fit_attenuation(x, 5.0 * np.exp(-0.2 * x), extinction=0.4614, scattering=0.4611)
    >>> round(fit.c_eff.value, 6), round(fit.ratio.value, 4), fit.fit_range
    (0.2, 0.4335, (7.0, 41.0))
    """
    c = _check_positive("extinction", extinction)
    b = math.nan if scattering is None else _check_positive("scattering", scattering)
    x = _check_series("distance", distance, None)
    e = _check_series("energy", energy, x)
    err = None if energy_err is None else _check_series("energy_err", energy_err, x)
    if fit_range is None:
        mask, range_reason = attenuation_range(x, e, extinction=c, start=start, decades=decades)
    elif _empty_range(fit_range):  # e.g. a start of 3 / c beyond the end of the tank: NaN, not an error
        lo, hi = (float(v) for v in fit_range)
        range_reason = f"the fit range {lo:.4g} to {hi:.4g} mm is empty (it starts after it ends)"
        mask = np.zeros(x.shape, dtype=bool)
    else:
        lo, hi = _check_range(fit_range)
        range_reason = "given by the caller"
        mask = np.isfinite(x) & (x >= lo) & (x <= hi) & np.isfinite(e) & (e > 0)
    if err is not None:
        good_err = np.isfinite(err) & (err > 0)
        note = (
            f"{int((mask & ~good_err).sum())} points without a usable error were dropped"
            if np.any(mask & ~good_err)
            else ""
        )
        mask &= good_err
    else:
        note = ""
    n = int(mask.sum())
    rng = (float(x[mask].min()), float(x[mask].max())) if n else (math.nan, math.nan)

    def failed(reason: str) -> AttenuationFit:
        return AttenuationFit(
            Estimate.failed(reason),
            Estimate.failed(reason),
            c,
            rng,
            range_reason,
            scattering=b,
            n_points=n,
            c_eff_bootstrap=Estimate.failed(reason),
            ratio_bootstrap=Estimate.failed(reason),
            reason=reason,
            note=note,
        )

    if n < MIN_POINTS:
        return failed(
            f"too few points: {n} distances with a positive E in the fit range ({range_reason}); "
            f"need >= {MIN_POINTS}"
        )
    xf, yf = x[mask], np.log(e[mask])
    sy = err[mask] / e[mask] if err is not None else np.ones_like(yf)
    design = np.column_stack([np.ones_like(xf), -xf]) / sy[:, None]
    theta, *_ = np.linalg.lstsq(design, yf / sy, rcond=None)
    resid = design @ theta - yf / sy
    dof = n - 2
    chi2 = float(resid @ resid)
    estimates, _, cov_reason = _covariance_estimates(design, chi2, dof, err is not None, theta, level)
    c_eff = estimates[1]
    return AttenuationFit(
        c_eff,
        c_eff.scaled(1.0 / c),
        c,
        rng,
        range_reason,
        scattering=b,
        log_amplitude=float(theta[0]),
        n_points=n,
        dof=dof,
        chi2=chi2,
        reason=cov_reason,
        note=note,
    )
