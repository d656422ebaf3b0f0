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


def _strip_integral(radius: ArrayLike, z: ArrayLike, half_y: float) -> NDArray[np.float64]:
    """``int_0^z min(half_y, sqrt(radius^2 - t^2)) dt`` (mm^2; zero chord beyond the radius), odd in z:
    a quarter of the disc ``r < radius`` inside the strip ``|y| < half_y`` between 0 and z, in closed
    form: ``h u`` up to ``reach``, where the chord falls below ``h``, then the circle's
    ``(v sqrt(R^2 - v^2) + R^2 asin(v / R)) / 2`` from ``reach`` to v, its arcsines' difference taken as
    one arctan2 (about 1e-12 at R = 500 mm, where the two arcsines lost 1e-9). Broadcasts ``radius``
    against ``z``."""
    r = np.asarray(radius, dtype=np.float64)
    zz = np.asarray(z, dtype=np.float64)
    u = np.minimum(np.abs(zz), r)
    reach = np.sqrt(np.clip((r - half_y) * (r + half_y), 0.0, None))
    v = np.maximum(u, reach)
    chord_v = np.sqrt(np.clip((r - v) * (r + v), 0.0, None))
    chord_reach = np.minimum(r, half_y)  # sqrt(r^2 - reach^2)
    angle = np.arctan2(v * chord_reach - reach * chord_v, chord_v * chord_reach + v * reach)
    return np.sign(zz) * (
        half_y * np.minimum(u, reach) + (v * chord_v - reach * chord_reach + r**2 * angle) / 2
    )


def slab_weights(r_edges: ArrayLike, z: ArrayLike, dy: float) -> NDArray[np.float64]:
    """Weights ``W`` (n_z, n_annuli), ``slab = W @ radial``: the share of slab bin i in annulus j, exact.

    ``r_edges``, ``z`` (evenly spaced centres, else ValueError) and ``dy`` in mm; rows sum to < 1 past the
    last annulus.

    >>> np.round(slab_weights(np.arange(0.0, 11.0), [0.0, 5.0], 2.0).sum(axis=1), 12)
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
    strip = _strip_integral(edges[None, :], z_edges[:, None], dy / 2.0)  # (n_z + 1, n_edges)
    inside = 2.0 * (strip[1:] - strip[:-1])  # area of r < edge inside each slab bin (mm^2)
    return np.diff(inside, axis=1) / (np.diff(z_edges)[:, None] * dy)
