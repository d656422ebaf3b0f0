"""The peak height and the FWHM of one cross-section profile, and the checks every width shares.

Each takes lateral bin centres ``z`` (mm, strictly increasing) and a profile of bin averages of the same
length (any unit) and returns an :class:`~mspsf.validate.estimate.Estimate`, NaN with a reason when the
profile has no usable signal. The methods and their measured biases: docs/estimators.md.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.estimate import Estimate
from mspsf.validate.profiles import check_axis

__all__ = [
    "GAUSSIAN_FWHM",
    "PeakMethod",
    "check_profile",
    "fwhm",
    "peak_estimate",
    "peak_height",
    "signal_problem",
]

GAUSSIAN_FWHM = 2.0 * math.sqrt(2.0 * math.log(2.0))
"""FWHM / sigma of a Gaussian, 2 sqrt(2 ln 2) = 2.35482."""

PeakMethod = Literal["quadratic", "smoothed", "max"]
TOP_FRACTION = 0.75
"""The peak's top: bins where the [1, 2, 1]-smoothed profile is >= this fraction of its maximum."""
MIN_TOP_BINS = 5
"""Fewest top bins for the log-parabola peak fit; narrower peaks use the three-point parabola."""
DEFAULT_SMOOTHING = 0.05
"""Default running-mean width for the FWHM crossings, as a fraction of the raw FWHM."""


def check_profile(z: ArrayLike, profile: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``z`` and ``profile`` as float64 arrays, or ValueError unless they are 1-D of the same length."""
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


def peak_estimate(z: NDArray[np.float64], p: NDArray[np.float64], method: str) -> tuple[float, int]:
    """The peak height by ``method`` (a :data:`PeakMethod`) and the index of the bin nearest the peak."""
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
    """The peak height (profile's unit) by ``peak``: "quadratic", "smoothed" or "max" (else ValueError).

    >>> z = np.arange(-5.0, 5.0) + 0.5  # the peak (1 at z = 0) lies between two bins
    >>> p = np.exp(-(z**2) / 8)
    >>> round(peak_height(z, p).value, 3), round(peak_height(z, p, peak="max").value, 3)
    (0.996, 0.969)
    """
    zz, p = check_profile(z, profile)
    problem = signal_problem(p)
    if problem:
        return Estimate.failed(problem)
    height, _ = peak_estimate(zz, p, peak)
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
    """Full width at half maximum (mm) from the outermost half-maximum crossings, no interval.

    ``peak``: how the peak is estimated (:func:`peak_height`); ``smoothing``: running-mean width for the
    crossings as a fraction of the raw FWHM (0 off; ValueError outside [0, 1)). NaN with a reason for a
    profile without signal or one that does not fall below half maximum before either end of ``z``.

    >>> z = np.linspace(-10, 10, 201)
    >>> round(fwhm(z, np.exp(-(z**2) / 2)).value, 3)  # sigma = 1 mm: 2.35482 mm
    2.355
    >>> fwhm(z, np.zeros_like(z)).reason
    'profile has no signal (all values <= 0)'
    """
    zz, p = check_profile(z, profile)
    if not (math.isfinite(smoothing) and 0.0 <= smoothing < 1.0):
        raise ValueError(f"smoothing = {smoothing!r} is outside the valid range 0 <= smoothing < 1")
    problem = signal_problem(p)
    if problem:
        return Estimate.failed(problem)
    height, _ = peak_estimate(zz, p, peak)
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
