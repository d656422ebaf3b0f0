"""A width that holds across regimes: the SAA near the entry, diffusion deep in, switched by transport depth.

The scattered-fluence FWHM of a pencil beam is described by the small-angle approximation
(:mod:`mspsf.model.small_angle`) while the light is still collimated and by slab diffusion
(:mod:`mspsf.model.diffusion`) once it has forgotten its direction. Both depend on the depth in
transport mean free paths ``T = (a + b (1 - g)) S``, so the combined width is

    FWHM(S) = FWHM_SAA(S)        if T < T*,
              FWHM_diffusion(S)  if T >= T*,

with one number ``T*`` fitted on training media (:func:`fit_switch_depth`) and judged on media that
played no part in the fit. Only Monte Carlo widths that are resolved count (:func:`resolved`): at
least :data:`MIN_RESOLVED_BINS` lateral bins wide, with a 95 % interval within +-:data:`GOOD_ERROR`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["GOOD_ERROR", "MIN_RESOLVED_BINS", "SwitchFit", "fit_switch_depth", "regime_fwhm", "resolved"]

GOOD_ERROR = 0.10
"""|relative error| under which a theory counts as holding."""
MIN_RESOLVED_BINS = 3.0
"""Fewest lateral bins a resolved MC width spans (narrower ones are set by the binning)."""


def resolved(value: ArrayLike, low: ArrayLike, high: ArrayLike, bin_width: float) -> NDArray[np.bool_]:
    """Where an MC width (mm) is resolved: finite, >= 3 bins, 95 % half-interval <= 10 % of it.

    >>> resolved([2.0, 20.0, 20.0], [1.9, 19.0, 15.0], [2.1, 21.0, 25.0], 1.0).tolist()
    [False, True, False]
    """
    v, lo, hi = (np.asarray(a, dtype=np.float64) for a in (value, low, high))
    with np.errstate(invalid="ignore"):
        return np.isfinite(v) & (v >= MIN_RESOLVED_BINS * bin_width) & ((hi - lo) / 2 <= GOOD_ERROR * v)


def regime_fwhm(
    saa: ArrayLike, diffusion: ArrayLike, transport_depth: ArrayLike, switch: float
) -> NDArray[np.float64]:
    """The combined FWHM (mm): the SAA's below the switch depth ``switch`` (transport mfp), diffusion's above.

    >>> regime_fwhm([5.0, 50.0], [90.0, 60.0], [0.5, 4.0], 2.0).tolist()
    [5.0, 60.0]
    """
    t = np.asarray(transport_depth, dtype=np.float64)
    return np.where(t < switch, np.asarray(saa, dtype=np.float64), np.asarray(diffusion, dtype=np.float64))


@dataclass(frozen=True)
class SwitchFit:
    """The fitted switch depth and how the combined width does on the points it was fitted to.

    Attributes: ``switch`` (transport mean free paths; any value in [``low``, ``high``) fits equally),
    ``n_points`` fitted, ``n_good`` of them within :data:`GOOD_ERROR`, ``max_error`` (largest
    |relative error| over them).
    """

    switch: float
    low: float
    high: float
    n_points: int
    n_good: int
    max_error: float


def _score(mc, saa, diffusion, depth, switch):
    predicted = regime_fwhm(saa, diffusion, depth, switch)
    with np.errstate(invalid="ignore", divide="ignore"):
        error = np.abs((mc - predicted) / mc)
    error = np.where(np.isfinite(error), error, math.inf)
    return int(np.sum(error < GOOD_ERROR)), float(np.max(error)) if error.size else math.nan


def fit_switch_depth(
    mc: ArrayLike, saa: ArrayLike, diffusion: ArrayLike, transport_depth: ArrayLike
) -> SwitchFit:
    """The switch depth that puts the most training points within 10 % (ties: the smallest worst error).

    Candidates are the midpoints between consecutive transport depths of the points (and beyond both
    ends); the result is the middle of the best interval of candidates. Arrays are the resolved
    training points only.

    >>> fit = fit_switch_depth([5.0, 50.0, 90.0], [5.0, 51.0, 300.0], [80.0, 80.0, 91.0], [0.5, 1.0, 6.0])
    >>> fit.n_good, fit.low, fit.high
    (3, 1.0, 6.0)
    """
    m, s, d, t = (np.asarray(a, dtype=np.float64).ravel() for a in (mc, saa, diffusion, transport_depth))
    if not (m.size == s.size == d.size == t.size) or m.size == 0:
        raise ValueError("mc, saa, diffusion and transport_depth must be non-empty and of one size")
    depths = np.unique(t)
    candidates = np.concatenate([[depths[0] / 2], (depths[1:] + depths[:-1]) / 2, [depths[-1] * 2]])
    scores = [_score(m, s, d, t, c) for c in candidates]
    best = max(scores, key=lambda x: (x[0], -x[1]))
    ties = [i for i, x in enumerate(scores) if x == best]
    # the interval of equally good switches: between the depths bracketing the tied candidates
    edges = np.concatenate([[0.0], depths, [math.inf]])
    low, high = float(edges[ties[0]]), float(edges[ties[-1] + 1])
    switch = (low + high) / 2 if math.isfinite(high) else 2 * low
    return SwitchFit(switch, low, high, m.size, best[0], best[1])
