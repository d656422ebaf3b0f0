"""Radial profiles of an (order, r, x) tally around the beam axis, and their map onto the laser plane.

For a homogeneous tank with the beam on its axis the tallies are symmetric about the axis, so the
density in an annulus ``r_lo <= r < r_hi`` (per unit volume) is the density at every point of it: the
laser-plane density at lateral offset z is the radial density at ``r = |z|``. The radial tally sees
every event, where the laser-plane slab ``|y| < dy / 2`` sees only ``(2 / pi) arcsin(dy / (2 r))`` of
those at radius r (1/24 at r = 30 mm for dy = 4 mm). Orders are kept apart: order 0 is the uncollided
flight (its events are the first collisions, all on the axis for a pencil beam), order 1 the rest.
Lengths in mm.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.profiles import DEFAULT_WINDOW_BINS, bin_edges, check_axis

__all__ = ["ORDERS", "radial_profiles", "slab_weights"]

ORDERS = {"all": (0, 1), "scattered": (1,), "first": (0,)}
"""Which orders a profile contains: ``"all"`` (the paper's profiles: every event), ``"scattered"``
(first collisions or the uncollided flight left out), ``"first"`` (only those)."""


def radial_profiles(
    tally: ArrayLike,
    x: ArrayLike,
    distances: Sequence[float],
    *,
    orders: str = "scattered",
    window: float | None = None,
) -> NDArray[np.float64]:
    """Radial profiles at ``distances`` (mm): the mean of the x columns within ``window / 2``.

    Parameters
    ----------
    tally : array_like, shape (..., 2, nr, nx)
        An (order, r, x) tally (leading axes such as seed batches are kept).
    x : array_like, shape (nx,)
        Bin centres along the beam, mm.
    distances : sequence of float
        Distances from the entry face, mm; one outside the tally gives a NaN profile.
    orders : {"all", "scattered", "first"}
        Which orders are summed (see :data:`ORDERS`).
    window : float, optional
        Full width of the averaging window along x, mm; default 3 bins.

    Returns
    -------
    ndarray, shape (..., n_distances, nr)

    Examples
    --------
    >>> tally = np.ones((2, 4, 10))
    >>> radial_profiles(tally, np.arange(10.0) + 0.5, [5.0, 50.0], orders="all")[:, 0]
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
    """The laser-plane slab bins as averages of the annuli: ``slab = W @ radial``.

    ``W[i, j]`` is the share of slab bin i (``|y| < dy / 2``, the z bin with centre ``z[i]``) that lies
    in annulus j, so that for a density constant within each annulus the slab bin's mean density is
    ``sum_j W[i, j] density[j]``. The slab beyond the last annulus gets no weight (rows then sum to
    less than one). Areas by the midpoint rule over ``samples`` points per z bin (exact to ~1e-6 of a
    bin for the default). ``z`` must be evenly spaced (the bin edges are the midpoints): a ValueError
    names a gap or an uneven spacing.

    >>> w = slab_weights(np.arange(0.0, 11.0), [0.0, 5.0], 2.0)
    >>> np.round(w.sum(axis=1), 6)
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
