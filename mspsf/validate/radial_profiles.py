"""Radial profiles of an (order, r, x) tally at given distances, and their map onto the laser plane.

Lengths in mm. Order 0 is the uncollided flight (its events the first collisions), order 1 the rest; why
the radial density at ``r = |z|`` is the laser-plane density: docs/validation.md (radial tallies).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.profiles import DEFAULT_WINDOW_BINS, bin_edges, check_axis

__all__ = ["ORDERS", "radial_profiles", "slab_weights"]

ORDERS = {"all": (0, 1), "scattered": (1,), "first": (0,)}
"""Orders summed: ``"all"`` (the paper's profiles), ``"scattered"`` (order 0 left out), ``"first"``."""


def radial_profiles(
    tally: ArrayLike,
    x: ArrayLike,
    distances: Sequence[float],
    *,
    orders: str = "scattered",
    window: float | None = None,
) -> NDArray[np.float64]:
    """Radial profiles at ``distances`` (mm): the mean of the x columns within ``window / 2``.

    ``tally`` (..., 2, nr, nx), leading axes kept; ``x`` (mm) bin centres; ``window`` (mm) full width, default
    3 bins. Returns (..., n_distances, nr), NaN outside the tally; ValueError for bad shapes or orders.

    >>> radial_profiles(np.ones((2, 4, 10)), np.arange(10.0) + 0.5, [5.0, 50.0], orders="all")[:, 0]
    array([ 2., nan])
    """
    if orders not in ORDERS:
        raise ValueError(f"orders = {orders!r} is not valid; valid: {', '.join(ORDERS)}")
    xx = check_axis("x", x, min_size=2)
    array = np.asarray(tally, dtype=np.float64)
    if array.ndim < 3 or array.shape[-3] != 2 or array.shape[-1] != xx.size:
        raise ValueError(
            f"tally has shape {array.shape}; expected (..., 2, nr, {xx.size}) = (..., order, r, x)"
        )
    summed = array[..., list(ORDERS[orders]), :, :].sum(axis=-3)
    dx = float(np.median(np.diff(xx)))
    half = (DEFAULT_WINDOW_BINS * dx if window is None else float(window)) / 2.0
    edges = bin_edges(xx)
    out = []
    for distance in distances:
        d = float(distance)
        if not (np.isfinite(d) and edges[0] <= d <= edges[-1]):
            out.append(np.full(summed.shape[:-1], np.nan))
            continue
        selected = np.flatnonzero(np.abs(xx - d) <= half + 1e-9 * dx)
        if selected.size == 0:
            selected = np.array([int(np.argmin(np.abs(xx - d)))])
        out.append(summed[..., selected].mean(axis=-1))
    return np.stack(out, axis=-2)


def _area_inside(radius: float, z_lo: float, z_hi: float, half_y: float, samples: int) -> float:
    """Area of the disc ``r < radius`` inside the rectangle z_lo..z_hi, |y| < half_y (mm^2), midpoint rule."""
    z = z_lo + (np.arange(samples) + 0.5) * (z_hi - z_lo) / samples
    chord = np.sqrt(np.clip(radius**2 - z**2, 0.0, None))
    return float(np.sum(2.0 * np.minimum(half_y, chord)) * (z_hi - z_lo) / samples)


def slab_weights(r_edges: ArrayLike, z: ArrayLike, dy: float, *, samples: int = 2000) -> NDArray[np.float64]:
    """Weights ``W`` (n_z, n_annuli), ``slab = W @ radial``: the share of slab bin i in annulus j.

    ``r_edges``, ``z`` (evenly spaced centres, else ValueError) and ``dy`` in mm; rows sum to < 1 past the
    last annulus.

    >>> np.round(slab_weights(np.arange(0.0, 11.0), [0.0, 5.0], 2.0).sum(axis=1), 6)
    array([1., 1.])
    """
    edges = check_axis("r_edges", r_edges)
    zc = check_axis("z", z, min_size=2)
    spacing = np.diff(zc)
    if not np.allclose(spacing, spacing[0], rtol=1e-6, atol=0.0):
        raise ValueError(
            f"z has gaps or uneven spacing (bin spacings {spacing.min():g} to {spacing.max():g} mm), so "
            "its bin edges would be wrong; give the whole, evenly spaced z axis and select rows of the "
            "weights afterwards"
        )
    if not (np.isfinite(dy) and dy > 0):
        raise ValueError(f"dy = {dy!r} is not valid; expected a slab thickness > 0 mm")
    z_edges = bin_edges(zc)
    weights = np.zeros((zc.size, edges.size - 1))
    for i in range(zc.size):
        lo, hi = float(z_edges[i]), float(z_edges[i + 1])
        inside = np.array([_area_inside(float(r), lo, hi, dy / 2.0, samples) for r in edges])
        weights[i] = np.diff(inside) / ((hi - lo) * dy)
    return weights
