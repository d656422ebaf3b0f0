"""Synthetic radial profiles with known widths, bin-averaged exactly, and Poisson-noisy batches of them.

Written from the formulas (not from :mod:`mspsf.validate.radial`), for its tests and for the bias and
coverage study ``benchmarks/radial_width_accuracy.py``. Each profile is the exact average of a density
over each annulus ``[r_lo, r_hi]`` (per unit area of the annulus), as a radial tally divided by the
annulus volume is. Radii in mm; densities in arbitrary units.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy import optimize, special

__all__ = [
    "axial_line",
    "binned_cusp",
    "binned_gaussian",
    "fwhm_of",
    "noisy_batches",
]


def binned_gaussian(r_edges: NDArray[np.float64], sigma: float, height: float = 1.0) -> NDArray[np.float64]:
    """Annulus averages of ``height exp(-r^2 / (2 sigma^2))`` (sigma: per-coordinate, mm).

    In ``u = r^2`` the annulus average is the plain average over ``[r_lo^2, r_hi^2]``.
    """
    u = np.asarray(r_edges, dtype=np.float64) ** 2
    scale = 2.0 * sigma**2
    return height * scale * -np.diff(np.exp(-u / scale)) / np.diff(u)


def binned_cusp(r_edges: NDArray[np.float64], amplitude: float, r_cut: float) -> NDArray[np.float64]:
    """Annulus averages of ``amplitude / r * exp(-r^2 / (2 r_cut^2))``: a 1/r cusp on the axis.

    ``int (A/r) e^(-r^2/2c^2) 2 pi r dr = 2 pi A c sqrt(pi/2) erf(r / (sqrt(2) c))``.
    """
    r = np.asarray(r_edges, dtype=np.float64)
    inner = amplitude * r_cut * math.sqrt(math.pi / 2.0) * special.erf(r / (math.sqrt(2.0) * r_cut))
    return 2.0 * np.diff(inner) / np.diff(r**2)


def axial_line(r_edges: NDArray[np.float64], power: float) -> NDArray[np.float64]:
    """A line on the axis carrying ``power`` per mm: all of it in the first bin, ``power / (pi r_1^2)``."""
    out = np.zeros(len(r_edges) - 1)
    out[0] = power / (math.pi * r_edges[1] ** 2)
    return out


def fwhm_of(density: Callable[[float], float], r_high: float) -> float:
    """``2 r`` (mm) where a continuous, decreasing ``density(r)`` falls to half its value at 0; r < r_high."""
    half = 0.5 * density(0.0)
    return 2.0 * optimize.brentq(lambda r: density(r) - half, 0.0, r_high, xtol=1e-13, rtol=1e-13)


def noisy_batches(
    r_edges: NDArray[np.float64],
    expected: NDArray[np.float64],
    events: float,
    batches: int,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """``batches`` independent tallies of ``expected`` with Poisson counts, ``events`` in all per batch.

    Bin k receives Poisson(events * p_k) counts with p_k its share of the power
    ``expected_k pi (r_hi^2 - r_lo^2)``; the result is rescaled so that its expectation is ``expected``.
    The relative noise of bin k is ``1 / sqrt(events p_k)``. Shape ``(batches, nr)``.
    """
    power = expected * np.pi * np.diff(np.asarray(r_edges, dtype=np.float64) ** 2)
    share = power / power.sum()
    counts = rng.poisson(events * share, size=(batches, share.size))
    per_count = np.divide(expected, events * share, out=np.zeros_like(share), where=share > 0)
    return counts * per_count
