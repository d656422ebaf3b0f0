"""The Gaussian core of one cross-section profile and the share of the profile it misses.

:func:`gaussian_fit` fits a Gaussian on a constant pedestal to the bins around a profile's peak (z in mm,
bin averages); :func:`missed_fraction` (1) is the share outside it, the paper's wide low component. Why
this window, the pedestal and the bin-averaged model: ``docs/estimators.md``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize, special

from mspsf.validate.estimate import Estimate, t_quantile
from mspsf.validate.half_maximum import (
    GAUSSIAN_FWHM,
    check_profile,
    peak_estimate,
    signal_problem,
)
from mspsf.validate.options import DEFAULT_FLOOR, SlabOptions
from mspsf.validate.profiles import bin_edges

__all__ = ["GaussianFit", "gaussian_fit", "missed_fraction"]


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
    """A Gaussian ``amplitude exp(-(z - center)^2 / (2 sigma^2))`` (+ ``pedestal``) fitted to a core:
    ``sigma`` (mm) with a covariance interval (Student t, ``n_points - n_params`` dof); ``amplitude``,
    ``pedestal`` in the profile's unit (pedestal 0 if not fitted); ``center`` (mm), the fixed one if given;
    ``window`` (mm) the first and last bin centre fitted, ``floor`` its lower end as a fraction of the
    peak; ``missed_fraction`` (1) without interval; ``reason`` empty when the fit worked."""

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
    errors: ArrayLike | None = None,
    *,
    pedestal: bool = True,
    binned: bool = True,
    options: SlabOptions = SlabOptions(),
) -> GaussianFit:
    """Fit ``amplitude exp(-(z - center)^2 / (2 sigma^2)) + pedestal`` to the core of a profile.

    ``z`` (mm) bin centres, ``profile`` their averages; ``errors`` (optional, same shape) weights 1/errors^2
    with an absolute covariance. The core: the bins around the peak above ``options.gaussian_floor`` of its
    height (0 <= floor < 1, else ValueError), at least ``n_params + 2``; ``options.center`` (mm) fixes the
    centre; ``pedestal`` fits a constant (unbounded); ``binned`` fits bin averages. NaN sigma with a reason
    for no signal, too small a window, errors there not finite > 0, or no convergence.

    >>> z = np.linspace(-10, 10, 41)
    >>> fit = gaussian_fit(z, 3.0 * np.exp(-(z**2) / (2 * 1.7**2)), binned=False)
    >>> round(fit.sigma.value, 6), round(fit.amplitude, 6), round(fit.missed_fraction.value, 4)
    (1.7, 3.0, 0.0)
    """
    zz, p = check_profile(z, profile)
    floor, center, level = options.gaussian_floor, options.center, options.level
    if not 0.0 <= floor < 1.0:
        raise ValueError(f"gaussian_floor = {floor!r} is outside the valid range 0 <= floor < 1")
    err = None
    if errors is not None:
        err = np.asarray(errors, dtype=np.float64)
        if err.shape != p.shape:
            raise ValueError(f"errors has shape {err.shape}; expected the profile's shape {p.shape}")
    problem = signal_problem(p)
    if problem:
        return GaussianFit._failed(problem, floor, binned)
    height, i_peak = peak_estimate(zz, p, options.peak)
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
    """``1 - integral(Gaussian) / integral(profile)`` over the bin edges of ``z`` (1), pedestal not counted;
    NaN with a reason for a failed fit, a profile without signal or a non-positive profile integral.

    >>> z = np.linspace(-20, 20, 81)
    >>> core = np.exp(-(z**2) / 2)
    >>> round(missed_fraction(z, 1.25 * core, gaussian_fit(z, core, binned=False)).value, 3)
    0.2
    """
    zz, p = check_profile(z, profile)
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
