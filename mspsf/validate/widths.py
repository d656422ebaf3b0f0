"""Widths of one cross-section profile: FWHM, Gaussian-fit sigma, rms width, and the missed fraction.

Every function takes lateral bin centres ``z`` (mm, strictly increasing) and a 1-D profile of the same
length (any unit: a tally per mm^3 or a fluence per mm^2), and returns an :class:`Estimate` (or a
:class:`GaussianFit`) whose value is NaN with a reason when the profile has no usable signal.
Profile values are taken as bin averages, as Monte Carlo tallies are.

Choices, and why:

* **Peak height** (``peak="quadratic"``, the default): when at least 5 bins form the top of the peak
  (the [1, 2, 1]-smoothed profile >= 75 % of its maximum), the vertex of a least-squares parabola
  fitted to ``log(profile)`` over them (exact for a Gaussian; averaging over many bins removes the
  upward bias of picking the largest noisy bin, about +2 noise standard deviations); otherwise the
  vertex of the parabola through the maximum bin and its two neighbours, falling back to the maximum
  itself when that parabola is not concave or its vertex lies outside the three bins. The latter
  removes most of the peak-between-bins error of the raw maximum: for a bin-averaged Gaussian of
  sigma = 1.5 bins centred on a bin edge it gives 0.971 of the unbinned peak where the raw maximum
  gives 0.931. ``peak="max"`` takes the raw maximum.
  ``peak="smoothed"`` takes the maximum of the profile smoothed with the [1, 2, 1] / 4 kernel: robust
  to one noisy bin, but biased low by the smoothing (0.85 at sigma = 1.5 bins, 0.97 at 3 bins), so
  only for well-resolved profiles.
* **FWHM**: linear interpolation of the half-maximum crossings, using the *outermost* crossings on
  each side (a noise dip inside the core does not shorten it). For profiles many bins wide the
  crossings are taken on a running mean over 5 % of the raw FWHM, because on a long noisy flank the
  outermost raw crossing is a noise excursion (an upward bias of several percent at 5 % noise per
  bin). NaN when the profile does not fall below half maximum before either end of ``z``. For a
  bin-averaged Gaussian the FWHM is 2.35482 sigma within +2 % for sigma >= 2 bins and +5 % for
  sigma >= 1.5 bins (bin averaging plus linear interpolation; both widen it).
* **Gaussian sigma**: least-squares fit (``scipy.optimize.curve_fit``) of a Gaussian on a constant
  pedestal to the *core*: the contiguous bins around the peak down to ``floor`` (default 0.15) of the
  peak height, where the profile is "mostly Gaussian" (the paper); the wide, low, non-Gaussian
  component dominates below ~10-20 % of the peak and would widen the fit. The pedestal takes the
  wide component's nearly flat height under the core. With ``binned=True`` (default) the model is the
  Gaussian averaged over each bin (erf differences), so coarse binning does not bias sigma.
* **rms width**: the square root of the second central moment, within an optional window around the
  centre, with Sheppard's correction ``dz^2 / 12`` for bin averaging (so a pure Gaussian gives its
  sigma). It weights the tails strongly, so it measures the wide component too.
* **Missed fraction**: ``1 - (integral of the fitted Gaussian) / (integral of the profile)``, both
  over the profile's whole z range, the pedestal not counted as Gaussian: the share of the profile the
  Gaussian misses (the paper's wide low component). For a mixture of a core and a wide part of weight
  f that is >= 5 times wider, it recovers f within about 0.01; for a pure Gaussian it is 0.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize, special

from mspsf.validate.estimate import Estimate, t_quantile
from mspsf.validate.profiles import bin_edges, check_axis

__all__ = [
    "GAUSSIAN_FWHM",
    "GaussianFit",
    "fwhm",
    "gaussian_fit",
    "missed_fraction",
    "peak_height",
    "rms_width",
    "signal_problem",
]

GAUSSIAN_FWHM = 2.0 * math.sqrt(2.0 * math.log(2.0))
"""FWHM / sigma of a Gaussian, 2 sqrt(2 ln 2) = 2.35482."""

PeakMethod = Literal["quadratic", "smoothed", "max"]
TOP_FRACTION = 0.75
"""The "top" of a peak: bins where the [1, 2, 1]-smoothed profile is >= this fraction of its maximum."""
MIN_TOP_BINS = 5
"""Fewest top bins for the log-parabola peak fit; narrower peaks use the three-point parabola."""
DEFAULT_SMOOTHING = 0.05
"""Default running-mean width for the FWHM crossings, as a fraction of the raw FWHM."""
DEFAULT_FLOOR = 0.15
"""Default lower end of the Gaussian-fit window, as a fraction of the peak height."""


def _check_profile(z: ArrayLike, profile: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    zz = check_axis("z", z, min_size=3)
    p = np.asarray(profile, dtype=np.float64)
    if p.shape != zz.shape:
        raise ValueError(f"profile has shape {p.shape}; expected a 1-D profile of shape {zz.shape} like z")
    return zz, p


def signal_problem(profile: ArrayLike) -> str:
    """Why a profile cannot be measured (``""`` when it can): all NaN, some NaN, no positive value.

    >>> signal_problem(np.zeros(5))
    'profile has no signal (all values <= 0)'
    >>> signal_problem([0.0, 1.0, 0.0])
    ''
    """
    p = np.asarray(profile, dtype=np.float64)
    if p.size == 0:
        return "profile is empty"
    finite = np.isfinite(p)
    if not finite.any():
        return "profile has no signal (all values NaN)"
    if not finite.all():
        return f"profile holds {int((~finite).sum())} non-finite values of {p.size}"
    if not (p > 0).any():
        return "profile has no signal (all values <= 0)"
    return ""


def _smooth121(p: NDArray[np.float64]) -> NDArray[np.float64]:
    padded = np.concatenate([[p[0]], p, [p[-1]]])
    return 0.25 * padded[:-2] + 0.5 * padded[1:-1] + 0.25 * padded[2:]


def _peak(z: NDArray[np.float64], p: NDArray[np.float64], method: str) -> tuple[float, int]:
    if method == "max":
        i = int(np.argmax(p))
        return float(p[i]), i
    if method == "smoothed":
        s = _smooth121(p)
        i = int(np.argmax(s))
        return float(s[i]), i
    if method != "quadratic":
        raise ValueError(f"peak = {method!r} is unknown; valid: 'quadratic', 'smoothed', 'max'")
    smooth = _smooth121(p)
    i_s = int(np.argmax(smooth))
    top = smooth >= TOP_FRACTION * smooth[i_s]
    lo, hi = i_s, i_s
    while lo > 0 and top[lo - 1]:
        lo -= 1
    while hi < p.size - 1 and top[hi + 1]:
        hi += 1
    if hi - lo + 1 >= MIN_TOP_BINS and np.all(p[lo : hi + 1] > 0):
        zt = z[lo : hi + 1] - z[i_s]
        c2, c1, c0 = np.polyfit(zt, np.log(p[lo : hi + 1]), 2)
        if c2 < 0 and zt[0] <= -c1 / (2.0 * c2) <= zt[-1]:
            return float(math.exp(c0 - c1 * c1 / (4.0 * c2))), i_s
    i = int(np.argmax(p))
    if i == 0 or i == p.size - 1:
        return float(p[i]), i
    z3 = z[i - 1 : i + 2] - z[i]
    c2, c1, c0 = np.polyfit(z3, p[i - 1 : i + 2], 2)
    if c2 >= 0:
        return float(p[i]), i
    vertex = -c1 / (2.0 * c2)
    if not z3[0] <= vertex <= z3[2]:
        return float(p[i]), i
    return float(max(c0 - c1 * c1 / (4.0 * c2), p[i])), i


def peak_height(z: ArrayLike, profile: ArrayLike, *, peak: PeakMethod = "quadratic") -> Estimate:
    """The peak height of a profile (in the profile's unit), estimated as described in the module doc.

    Examples
    --------
    >>> z = np.arange(-5.0, 5.0) + 0.5  # the peak (1 at z = 0) lies between two bins
    >>> p = np.exp(-(z**2) / 8)
    >>> round(peak_height(z, p).value, 3), round(peak_height(z, p, peak="max").value, 3)
    (0.996, 0.969)
    """
    zz, p = _check_profile(z, profile)
    problem = signal_problem(p)
    if problem:
        return Estimate.failed(problem)
    height, _ = _peak(zz, p, peak)
    return Estimate(height, method="")


def _crossings(z: NDArray[np.float64], p: NDArray[np.float64], half: float) -> tuple[float, float] | str:
    above = np.flatnonzero(p >= half)
    if above.size == 0:
        return "no bin reaches half maximum"
    left, right = int(above[0]), int(above[-1])
    if left == 0:
        return f"profile does not fall below half maximum before the low z edge ({z[0]:g} mm)"
    if right == p.size - 1:
        return f"profile does not fall below half maximum before the high z edge ({z[-1]:g} mm)"
    z_left = z[left - 1] + (half - p[left - 1]) * (z[left] - z[left - 1]) / (p[left] - p[left - 1])
    z_right = z[right] + (p[right] - half) * (z[right + 1] - z[right]) / (p[right] - p[right + 1])
    return float(z_left), float(z_right)


def _boxcar(p: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    kernel = np.ones(n)
    return np.convolve(p, kernel, mode="same") / np.convolve(np.ones_like(p), kernel, mode="same")


def fwhm(
    z: ArrayLike, profile: ArrayLike, *, peak: PeakMethod = "quadratic", smoothing: float = DEFAULT_SMOOTHING
) -> Estimate:
    """Full width at half maximum of a profile, mm.

    Half maximum is half the :func:`peak_height`; the crossings are linearly interpolated between
    the bins on either side of the outermost bins at or above half maximum. For a profile many bins
    wide the crossings are found on a lightly smoothed copy: a running mean over ``smoothing`` times
    the raw FWHM (rounded down to an odd number of bins; no smoothing below 3 bins). On a noisy flank
    spanning many bins the outermost raw crossing is a noise excursion and biases the FWHM upwards
    (by several percent for a profile ~500 bins wide at 5 % noise per bin); the running mean removes that
    and widens a Gaussian's FWHM by only ``(smoothing * 2.35482)^2 / 24``, under 0.1 % at 0.05.

    Parameters
    ----------
    z : array_like, shape (nz,)
        Lateral bin centres, mm.
    profile : array_like, shape (nz,)
        The profile (bin averages).
    peak : {"quadratic", "smoothed", "max"}
        How the peak height is estimated (see the module docstring).
    smoothing : float
        Running-mean width as a fraction of the raw FWHM (default 0.05; 0 turns it off).

    Returns
    -------
    Estimate
        The FWHM in mm, without an interval (see :mod:`mspsf.validate.bootstrap` for one). NaN with a
        reason for a profile without signal or one that does not fall below half maximum within z.

    Examples
    --------
    >>> z = np.linspace(-10, 10, 201)
    >>> round(fwhm(z, np.exp(-(z**2) / 2)).value, 3)  # sigma = 1 mm: 2.35482 mm
    2.355
    >>> fwhm(z, np.zeros_like(z)).reason
    'profile has no signal (all values <= 0)'
    """
    zz, p = _check_profile(z, profile)
    if not (math.isfinite(smoothing) and 0.0 <= smoothing < 1.0):
        raise ValueError(f"smoothing = {smoothing!r} is outside the valid range 0 <= smoothing < 1")
    problem = signal_problem(p)
    if problem:
        return Estimate.failed(problem)
    height, _ = _peak(zz, p, peak)
    half = height / 2.0
    crossings = _crossings(zz, p, half)
    if isinstance(crossings, str):
        return Estimate.failed(crossings)
    width = crossings[1] - crossings[0]
    n_box = int(smoothing * width / float(np.median(np.diff(zz))))
    n_box -= 1 - n_box % 2
    if n_box >= 3:
        # A sharp spike on a wider halo can be flattened below half maximum by the running mean: keep
        # the raw crossings then.
        smoothed = _crossings(zz, _boxcar(p, n_box), half)
        if not isinstance(smoothed, str):
            width = smoothed[1] - smoothed[0]
    return Estimate(float(width), method="")


def _gauss_point(
    zz: NDArray[np.float64], amplitude: float, center: float, sigma: float
) -> NDArray[np.float64]:
    return amplitude * np.exp(-0.5 * ((zz - center) / sigma) ** 2)


def _gauss_binned(
    lo: NDArray[np.float64], hi: NDArray[np.float64], amplitude: float, center: float, sigma: float
) -> NDArray[np.float64]:
    s = math.sqrt(2.0) * sigma
    integral = special.erf((hi - center) / s) - special.erf((lo - center) / s)
    return amplitude * sigma * math.sqrt(math.pi / 2.0) * integral / (hi - lo)


def _gauss_integral(lo: float, hi: float, amplitude: float, center: float, sigma: float) -> float:
    s = math.sqrt(2.0) * sigma
    return float(
        amplitude
        * sigma
        * math.sqrt(math.pi / 2.0)
        * (special.erf((hi - center) / s) - special.erf((lo - center) / s))
    )


@dataclass(frozen=True)
class GaussianFit:
    """A Gaussian ``amplitude * exp(-(z - center)^2 / (2 sigma^2))`` (+ pedestal) fitted to a core.

    Attributes
    ----------
    sigma : Estimate
        Standard deviation in mm with its covariance interval (Student t, ``n_points - n_params``
        degrees of freedom).
    amplitude : float
        Peak height of the Gaussian (profile unit).
    center : float
        Centre in mm (the fixed value when the centre was not fitted).
    pedestal : float
        Fitted constant under the core (profile unit; 0 when not fitted).
    window : tuple of float
        Centres (mm) of the first and last bin fitted.
    floor : float
        The window's lower end as a fraction of the peak height.
    n_points : int
        Number of bins fitted.
    binned : bool
        Whether the model was averaged over bins.
    missed_fraction : Estimate
        ``1 - integral(Gaussian) / integral(profile)`` over the profile's z range (no interval).
    reason : str
        Why the fit failed; empty when it worked.
    """

    sigma: Estimate
    amplitude: float = math.nan
    center: float = math.nan
    pedestal: float = 0.0
    window: tuple[float, float] = (math.nan, math.nan)
    floor: float = DEFAULT_FLOOR
    n_points: int = 0
    binned: bool = True
    missed_fraction: Estimate = field(default_factory=lambda: Estimate.failed("no fit"))
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.sigma.ok

    @property
    def fwhm(self) -> float:
        """FWHM of the fitted Gaussian, mm (2.35482 sigma)."""
        return GAUSSIAN_FWHM * self.sigma.value

    def __call__(self, z: ArrayLike) -> NDArray[np.float64]:
        """The fitted Gaussian (without the pedestal) at points ``z`` (mm), not bin-averaged."""
        return _gauss_point(np.asarray(z, dtype=np.float64), self.amplitude, self.center, self.sigma.value)

    @classmethod
    def _failed(cls, reason: str, floor: float, binned: bool) -> GaussianFit:
        return cls(
            Estimate.failed(reason),
            floor=floor,
            binned=binned,
            missed_fraction=Estimate.failed(reason),
            reason=reason,
        )


def gaussian_fit(
    z: ArrayLike,
    profile: ArrayLike,
    *,
    floor: float = DEFAULT_FLOOR,
    pedestal: bool = True,
    center: float | None = None,
    binned: bool = True,
    errors: ArrayLike | None = None,
    peak: PeakMethod = "quadratic",
    level: float = 0.95,
) -> GaussianFit:
    """Fit a Gaussian to the core of a profile (the contiguous bins around the peak above ``floor``).

    The model is ``amplitude * exp(-(z - center)^2 / (2 sigma^2)) + pedestal`` (bin-averaged by
    default). The constant pedestal stands in for the wide low component under the core: that
    component is several times wider than the core, so across the core window it is nearly flat.
    With it, sigma is the core's and :func:`missed_fraction` recovers the wide component's weight
    (within 0.01 for a wide part >= 5 times wider than the core, weight <= 0.3); without it
    (``pedestal=False``) the Gaussian absorbs the wide part's height under the core and sigma and the
    missed fraction are biased (0.15 instead of 0.2 for weight 0.2, 8 times wider).

    Parameters
    ----------
    z : array_like, shape (nz,)
        Lateral bin centres, mm.
    profile : array_like, shape (nz,)
        The profile (bin averages).
    floor : float
        Lower end of the fit window as a fraction of the peak height, 0 <= floor < 1 (default 0.15:
        the core, where the profile is mostly Gaussian). If fewer than ``n_params + 2`` bins pass,
        the window is widened symmetrically around the peak to that many (coarse binning).
    pedestal : bool
        Fit a constant pedestal with the Gaussian (default True). It is not bounded: noise can make it
        slightly negative, and the missed fraction then slightly negative too.
    center : float, optional
        Fix the centre (mm; e.g. 0, the beam axis) instead of fitting it.
    binned : bool
        Fit the bin-averaged Gaussian (default) rather than its values at bin centres.
    errors : array_like, optional
        Standard errors of the profile values; weights ``1 / errors^2`` and an absolute covariance.
        Without them the fit is unweighted and the covariance is scaled by the residual variance.
    peak : {"quadratic", "smoothed", "max"}
        Peak-height estimate used for the window.
    level : float
        Probability content of the interval on sigma.

    Returns
    -------
    GaussianFit
        NaN sigma with a reason for a profile without signal, a window that cannot hold
        ``n_params + 2`` bins, or a fit that does not converge.

    Examples
    --------
    >>> z = np.linspace(-10, 10, 41)
    >>> fit = gaussian_fit(z, 3.0 * np.exp(-(z**2) / (2 * 1.7**2)), binned=False)
    >>> round(fit.sigma.value, 6), round(fit.amplitude, 6), round(fit.missed_fraction.value, 4)
    (1.7, 3.0, 0.0)
    """
    zz, p = _check_profile(z, profile)
    if not 0.0 <= floor < 1.0:
        raise ValueError(f"floor = {floor!r} is outside the valid range 0 <= floor < 1")
    err = None
    if errors is not None:
        err = np.asarray(errors, dtype=np.float64)
        if err.shape != p.shape:
            raise ValueError(f"errors has shape {err.shape}; expected the profile's shape {p.shape}")
    problem = signal_problem(p)
    if problem:
        return GaussianFit._failed(problem, floor, binned)
    height, i_peak = _peak(zz, p, peak)
    below = p < floor * height
    lo = i_peak
    while lo > 0 and not below[lo - 1]:
        lo -= 1
    hi = i_peak
    while hi < p.size - 1 and not below[hi + 1]:
        hi += 1
    n_params = 2 + (center is None) + pedestal
    need = n_params + 2
    while hi - lo + 1 < need and (lo > 0 or hi < p.size - 1):
        if lo > 0:
            lo -= 1
        if hi - lo + 1 < need and hi < p.size - 1:
            hi += 1
    n = hi - lo + 1
    if n < need:
        return GaussianFit._failed(
            f"Gaussian fit window has {n} bins; need >= {need} for {n_params} parameters", floor, binned
        )
    sel = slice(lo, hi + 1)
    edges = bin_edges(zz)
    zs, ps = zz[sel], p[sel]
    e_lo, e_hi = edges[:-1][sel], edges[1:][sel]
    es = None
    if err is not None:
        es = err[sel]
        if not np.all(np.isfinite(es) & (es > 0)):
            return GaussianFit._failed("errors in the fit window are not all finite and > 0", floor, binned)

    def unpack(theta: tuple[float, ...]) -> tuple[float, float, float, float]:
        values = list(theta)
        amp = values.pop(0)
        mu = float(center) if center is not None else values.pop(0)
        sig = values.pop(0)
        ped = values.pop(0) if pedestal else 0.0
        return amp, mu, sig, ped

    def model(_zs: NDArray[np.float64], *theta: float) -> NDArray[np.float64]:
        amp, mu, sig, ped = unpack(theta)
        if binned:
            return _gauss_binned(e_lo, e_hi, amp, mu, sig) + ped
        return _gauss_point(_zs, amp, mu, sig) + ped

    weights = np.clip(ps, 0.0, None)
    mu0 = float(np.sum(weights * zs) / np.sum(weights)) if center is None else float(center)
    var0 = float(np.sum(weights * (zs - mu0) ** 2) / np.sum(weights))
    sigma0 = max(math.sqrt(max(var0, 0.0)), 0.5 * float(np.min(np.diff(zz))))
    span = float(zz[-1] - zz[0])
    p0, lower, upper = [height], [0.0], [np.inf]
    if center is None:
        p0.append(mu0)
        lower.append(float(zs[0]) - 1e-9)
        upper.append(float(zs[-1]) + 1e-9)
    p0.append(sigma0)
    lower.append(1e-9 * span)
    upper.append(10.0 * span)
    i_sigma = len(p0) - 1
    if pedestal:
        p0.append(0.0)
        lower.append(-np.inf)
        upper.append(np.inf)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optimize.OptimizeWarning)
            theta, cov = optimize.curve_fit(
                model,
                zs,
                ps,
                p0=p0,
                sigma=es,
                absolute_sigma=es is not None,
                bounds=(lower, upper),
                method="trf",
                x_scale="jac",
                xtol=1e-10,
                ftol=1e-10,
            )
    except (RuntimeError, ValueError) as exc:
        return GaussianFit._failed(f"Gaussian fit did not converge: {exc}", floor, binned)
    amp, mu, sig, ped = unpack(tuple(theta))
    var = cov[i_sigma, i_sigma]
    se = float(math.sqrt(var)) if np.all(np.isfinite(cov)) and var >= 0 else math.nan
    dof = n - n_params
    if math.isfinite(se):
        t = t_quantile(level, dof)
        sigma_est = Estimate(sig, sig - t * se, sig + t * se, stderr=se, level=level, method="covariance")
    else:
        sigma_est = Estimate(sig, reason="covariance of the Gaussian fit could not be estimated")
    fit = GaussianFit(
        sigma_est,
        amplitude=float(amp),
        center=float(mu),
        pedestal=float(ped),
        window=(float(zs[0]), float(zs[-1])),
        floor=floor,
        n_points=n,
        binned=binned,
    )
    return replace(fit, missed_fraction=missed_fraction(zz, p, fit))


def missed_fraction(z: ArrayLike, profile: ArrayLike, fit: GaussianFit) -> Estimate:
    """``1 - integral(Gaussian) / integral(profile)`` over the profile's z range (dimensionless).

    Integrals run over the bin edges of ``z``; the profile's as the sum of bin averages times bin
    widths, the Gaussian's exactly (erf). A positive value is the share of the profile outside the
    fitted Gaussian, the paper's wide low component.

    Examples
    --------
    >>> z = np.linspace(-20, 20, 81)
    >>> core = np.exp(-(z**2) / 2)
    >>> fit = gaussian_fit(z, core, binned=False)
    >>> round(missed_fraction(z, 1.25 * core, fit).value, 3)  # profile 25 % larger than the Gaussian
    0.2
    """
    zz, p = _check_profile(z, profile)
    if not fit.ok:
        return Estimate.failed(fit.reason or fit.sigma.reason)
    problem = signal_problem(p)
    if problem:
        return Estimate.failed(problem)
    edges = bin_edges(zz)
    total = float(np.sum(p * np.diff(edges)))
    if not total > 0:
        return Estimate.failed("profile integral is not positive")
    g = _gauss_integral(float(edges[0]), float(edges[-1]), fit.amplitude, fit.center, fit.sigma.value)
    return Estimate(1.0 - g / total)


def rms_width(
    z: ArrayLike,
    profile: ArrayLike,
    *,
    window: float | None = None,
    center: float | None = None,
    sheppard: bool = True,
) -> Estimate:
    """Root-mean-square lateral width (second central moment), mm.

    Parameters
    ----------
    z : array_like, shape (nz,)
        Lateral bin centres, mm.
    profile : array_like, shape (nz,)
        The profile (bin averages); negative values (noise after a subtraction) are kept.
    window : float, optional
        Half-width in mm of the window around the centre (``|z - center| <= window``); default: the
        whole profile. A window cuts the tails and so lowers the result (a Gaussian cut at 3 sigma
        gives 0.986 sigma).
    center : float, optional
        The centre in mm (e.g. 0, the beam axis). Default: the centroid of the profile, recomputed once
        inside the window.
    sheppard : bool
        Subtract ``dz^2 / 12`` (dz the median bin width) from the variance, the bias of bin averaging.

    Returns
    -------
    Estimate
        NaN with a reason when the profile has no signal, the window holds fewer than 3 bins, or the
        variance is not positive.

    Examples
    --------
    >>> z = np.linspace(-20, 20, 401)
    >>> round(rms_width(z, np.exp(-(z**2) / (2 * 2.0**2)), sheppard=False).value, 4)
    2.0
    """
    zz, p = _check_profile(z, profile)
    problem = signal_problem(p)
    if problem:
        return Estimate.failed(problem)
    if window is not None and not (math.isfinite(window) and window > 0):
        raise ValueError(f"window = {window!r} is not valid; expected a half-width > 0 mm")
    total = float(p.sum())
    if not total > 0:
        return Estimate.failed("profile sum is not positive")
    c = float(np.sum(p * zz) / total) if center is None else float(center)
    mask = np.ones(p.size, dtype=bool) if window is None else np.abs(zz - c) <= window
    if center is None and window is not None:
        s = float(p[mask].sum())
        if s > 0:
            c = float(np.sum(p[mask] * zz[mask]) / s)
            mask = np.abs(zz - c) <= window
    if int(mask.sum()) < 3:
        return Estimate.failed(f"rms window holds {int(mask.sum())} bins; need >= 3")
    pw, zw = p[mask], zz[mask]
    s = float(pw.sum())
    if not s > 0:
        return Estimate.failed("profile sum inside the rms window is not positive")
    variance = float(np.sum(pw * (zw - c) ** 2) / s)
    if sheppard:
        variance -= float(np.median(np.diff(zz))) ** 2 / 12.0
    if not variance > 0:
        return Estimate.failed("rms variance is not positive (profile narrower than a bin)")
    return Estimate(math.sqrt(variance))
