"""The root-mean-square width (mm) of one cross-section profile: z in mm, values bin averages.

The method (window, Sheppard's correction): docs/estimators.md.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from mspsf.validate.estimate import Estimate
from mspsf.validate.half_maximum import check_profile, signal_problem

__all__ = ["rms_width"]


def rms_width(
    z: ArrayLike,
    profile: ArrayLike,
    *,
    window: float | None = None,
    center: float | None = None,
    sheppard: bool = True,
) -> Estimate:
    """Root-mean-square lateral width (second central moment), mm, of ``profile`` on bin centres ``z`` (mm).

    ``window`` (mm): half-width kept around ``center`` (mm; default the centroid, recomputed in the window);
    ``sheppard``: subtract ``dz^2 / 12``. NaN with a reason for no signal, < 3 bins in the window or a
    variance <= 0 (negative bins are kept); ValueError for a window that is not > 0.

    >>> z = np.linspace(-20, 20, 401)
    >>> round(rms_width(z, np.exp(-(z**2) / (2 * 2.0**2)), sheppard=False).value, 4)
    2.0
    """
    zz, p = check_profile(z, profile)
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
