"""Cross-section profiles of a (z, x) tally at given distances along the beam.

``x`` runs along the beam (mm from the entry face), ``z`` across it (mm from the axis); the profile at
distance ``d`` is the mean of the x columns within ``window / 2`` of ``d`` (``docs/estimators.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PlaneBins",
    "Profile",
    "bin_edges",
    "check_axis",
    "cross_section",
    "cross_sections",
    "subtract_uncollided",
]


@dataclass(frozen=True, eq=False)
class PlaneBins:
    """The laser-plane tally's bins (mm): centres along (``x``) and across (``z``) the beam, the
    plane's thickness ``dy`` and the axis tally's radius, as :class:`mspsf.mc.tallies.ResolvedGrid` has."""

    x: NDArray[np.float64]
    z: NDArray[np.float64]
    dy: float
    axis_radius: float = 1.0

    @classmethod
    def of_dataset(cls, ds: Any) -> PlaneBins:
        """The bins of a Monte Carlo dataset (an ``xarray.Dataset`` with x and z and their attributes)."""
        return cls(
            ds["x"].values,
            ds["z"].values,
            float(ds.attrs["dy_mm"]),
            float(ds.attrs.get("axis_radius_mm", 1.0)),
        )


DEFAULT_WINDOW_BINS = 3
"""Default averaging window along x, in bins: the bin at the distance and one on each side."""


def check_axis(name: str, values: ArrayLike, *, min_size: int = 2) -> NDArray[np.float64]:
    """Return a coordinate array as float64, or raise ValueError unless it is 1-D, finite, increasing.

    >>> check_axis("z", [0.0, 1.0, 2.0]).dtype
    dtype('float64')
    """
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1 or array.size < min_size:
        raise ValueError(
            f"{name} has shape {array.shape}; expected a 1-D array of at least {min_size} values"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} holds non-finite values; expected finite bin centres in mm")
    if np.any(np.diff(array) <= 0):
        raise ValueError(f"{name} is not strictly increasing; expected bin centres in increasing order")
    return array


def bin_edges(centres: ArrayLike) -> NDArray[np.float64]:
    """Bin edges (mm) from bin centres: midpoints inside, half a spacing beyond each end.

    >>> bin_edges([0.5, 1.5, 2.5])
    array([0., 1., 2., 3.])
    """
    c = check_axis("centres", centres)
    mid = (c[1:] + c[:-1]) / 2.0
    return np.concatenate([[c[0] - (mid[0] - c[0])], mid, [c[-1] + (c[-1] - mid[-1])]])


@dataclass(frozen=True, eq=False)
class Profile:
    """A cross-section profile at ``distance`` (mm): ``values`` (..., nz) on bin centres ``z`` (mm), leading
    axes as in the tally; ``x_low``, ``x_high`` (mm) the first and last x bin averaged, ``n_bins`` their
    count; on failure ``reason`` is set, values and x_low/x_high NaN, n_bins 0."""

    z: NDArray[np.float64]
    values: NDArray[np.float64]
    distance: float
    x_low: float
    x_high: float
    n_bins: int
    reason: str = ""

    @property
    def ok(self) -> bool:
        return not self.reason


def _check_tally(tally: ArrayLike, x: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
    array = np.asarray(tally, dtype=np.float64)
    if array.ndim < 2 or array.shape[-2:] != (z.size, x.size):
        raise ValueError(
            f"tally has shape {array.shape}; expected (..., nz, nx) = (..., {z.size}, {x.size}) "
            "matching the z and x bin centres"
        )
    return array


def cross_section(
    tally: ArrayLike,
    x: ArrayLike,
    z: ArrayLike,
    distance: float,
    *,
    window: float | None = None,
) -> Profile:
    """The cross-section profile of a (..., nz, nx) tally at ``distance`` mm; leading axes are kept.

    ``x``, ``z`` (mm) strictly increasing bin centres; ``window`` (mm) the full width of the x window
    (the nearest column if none lies in it; default 3 bins). NaN values with a reason for a distance
    outside the x bin edges or not finite; ValueError for bad axes, shapes or window.

    >>> x, z = np.arange(10.0) + 0.5, np.linspace(-2.0, 2.0, 5)
    >>> tally = np.outer(np.exp(-(z**2) / 2), x)  # width constant, amplitude growing with x
    >>> p = cross_section(tally, x, z, 4.5)
    >>> p.n_bins, p.x_low, p.x_high, float(p.values[2])
    (3, 3.5, 5.5, 4.5)
    >>> cross_section(tally, x, z, 20.0).reason
    'distance 20 mm is outside the tally x range [0, 10] mm'
    """
    x = check_axis("x", x, min_size=1)
    z = check_axis("z", z)
    array = _check_tally(tally, x, z)
    lead = array.shape[:-2]
    dx = float(np.median(np.diff(x))) if x.size > 1 else 1.0
    if window is None:
        window = DEFAULT_WINDOW_BINS * dx
    window = float(window)
    if not np.isfinite(window) or window < 0:
        raise ValueError(f"window = {window!r} is not valid; expected a finite width >= 0 mm")
    distance = float(distance)
    edges = bin_edges(x) if x.size > 1 else np.array([x[0] - 0.5, x[0] + 0.5])

    def failed(reason: str) -> Profile:
        return Profile(z, np.full((*lead, z.size), np.nan), distance, np.nan, np.nan, 0, reason)

    if not np.isfinite(distance):
        return failed(f"distance {distance!r} is not finite")
    if distance < edges[0] or distance > edges[-1]:
        return failed(
            f"distance {distance:g} mm is outside the tally x range [{edges[0]:g}, {edges[-1]:g}] mm"
        )
    tol = 1e-9 * max(dx, 1.0)
    selected = np.flatnonzero(np.abs(x - distance) <= window / 2.0 + tol)
    if selected.size == 0:
        selected = np.array([int(np.argmin(np.abs(x - distance)))])
    values = array[..., selected].mean(axis=-1)
    return Profile(z, values, distance, float(x[selected[0]]), float(x[selected[-1]]), int(selected.size))


def subtract_uncollided(total: ArrayLike, uncollided: ArrayLike) -> NDArray[np.float64]:
    """The scattered-only part of a tally: ``total - uncollided`` (same shapes, same units).

    >>> subtract_uncollided([3.0, 5.0], [1.0, 4.0])
    array([2., 1.])
    """
    t = np.asarray(total, dtype=np.float64)
    u = np.asarray(uncollided, dtype=np.float64)
    if t.shape != u.shape:
        raise ValueError(f"uncollided has shape {u.shape}; expected the shape of total, {t.shape}")
    return t - u


def cross_sections(
    tally: ArrayLike,
    x: ArrayLike,
    z: ArrayLike,
    distances: ArrayLike,
    *,
    window: float | None = None,
) -> tuple[NDArray[np.float64], tuple[str, ...]]:
    """Profiles at several distances (mm): values of shape (..., n_distances, nz) and one reason each
    (empty when fine); parameters as in :func:`cross_section`.

    >>> x, z = np.arange(10.0) + 0.5, np.linspace(-2.0, 2.0, 5)
    >>> values, reasons = cross_sections(np.ones((2, 5, 10)), x, z, [2.0, 50.0])
    >>> values.shape, reasons[0] == "", bool(np.isnan(values[:, 1]).all())
    ((2, 2, 5), True, True)
    """
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim != 1:
        raise ValueError(f"distances has shape {d.shape}; expected a 1-D array of distances in mm")
    profiles = [cross_section(tally, x, z, float(v), window=window) for v in d]
    if not profiles:
        raise ValueError("distances is empty; expected at least one distance in mm")
    return np.stack([p.values for p in profiles], axis=-2), tuple(p.reason for p in profiles)
