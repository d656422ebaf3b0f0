"""The small-angle approximation read like the Monte Carlo: the same bins, the same estimators.

The SAA's scattered irradiance on the Monte Carlo's laser-plane bins, measured by the Monte Carlo's FWHM,
radial second moment and c_eff fit (:func:`saa_table`, over distance in mm). Details: docs/small_angle.md.
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from mspsf.model import small_angle as saa
from mspsf.scene import Medium
from mspsf.validate.attenuation import AttenuationFit, fit_attenuation, scene_fit_range
from mspsf.validate.estimate import Estimate
from mspsf.validate.half_maximum import fwhm
from mspsf.validate.profiles import PlaneBins, cross_section
from mspsf.validate.radial_moments import radial_second_moment

__all__ = ["relative_error", "saa_attenuation", "saa_profiles", "saa_table", "saa_table_for_dataset"]

_X_NODES = 3  # Gauss-Legendre points per x bin


def _column_nodes(x: NDArray[np.float64], distance: float, window: float | None) -> tuple[NDArray, NDArray]:
    """Depths (mm) and weights averaging the x bins that cross_section averages at ``distance``."""
    dummy = np.zeros((2, x.size))
    p = cross_section(dummy, x, [0.0, 1.0], distance, window=window)
    if not p.ok:
        raise ValueError(f"distance = {distance!r} mm: {p.reason}")
    dx = float(np.median(np.diff(x))) if x.size > 1 else 1.0
    g, w = np.polynomial.legendre.leggauss(_X_NODES)  # sums below are numpy's (BLAS sums vary by threads)
    centres = np.linspace(p.x_low, p.x_high, p.n_bins)
    depths = (centres[:, None] + 0.5 * dx * g[None, :]).ravel()
    weights = np.tile(w / 2.0, p.n_bins) / p.n_bins
    return depths, weights


def saa_profiles(
    medium: Medium,
    bins: PlaneBins,
    distances: ArrayLike,
    *,
    window: float | None = None,
    angles: saa.Angles = "sphere",
) -> NDArray[np.float64]:
    """SAA scattered irradiance (1/mm^2) on the Monte Carlo's laser-plane ``bins`` (mm), (n_distances, nz).

    ``distances``, ``window`` (mm) as in :func:`mspsf.validate.profiles.cross_section`, else ValueError.
    """
    xx = np.asarray(bins.x, dtype=np.float64)
    zz = np.asarray(bins.z, dtype=np.float64)
    dy = float(bins.dy)
    dz = float(np.median(np.diff(zz)))
    out = []
    for distance in np.atleast_1d(np.asarray(distances, dtype=np.float64)):
        depths, weights = _column_nodes(xx, float(distance), window)
        rows = [saa.rectangle_mean(medium, d, (-dy / 2, dy / 2), zz, dz, angles=angles) for d in depths]
        out.append(np.sum(weights[:, None] * np.array(rows), axis=0))
    return np.array(out)


def saa_attenuation(
    medium: Medium,
    x: ArrayLike,
    *,
    axis_radius: float,
    fit_range: tuple[float, float],
    angles: saa.Angles = "sphere",
) -> AttenuationFit:
    """The c_eff fit (:func:`~mspsf.validate.attenuation.fit_attenuation`, unweighted) of the SAA's axis
    reading ``(e^{-cz} + W(axis_radius)) / (pi R^2)`` per x bin; ``x``, ``axis_radius``, ``fit_range`` in mm.
    """
    xx = np.asarray(x, dtype=np.float64)
    dx = float(np.median(np.diff(xx)))
    g, w = np.polynomial.legendre.leggauss(_X_NODES)
    lo, hi = fit_range
    keep = (xx >= lo) & (xx <= hi)
    depths = (xx[keep][:, None] + 0.5 * dx * g[None, :]).ravel()
    values = np.sum(
        saa.axis_mean(medium, depths, axis_radius, angles=angles).reshape(-1, _X_NODES) * (w / 2.0), axis=1
    )
    return fit_attenuation(
        xx[keep], values, extinction=medium.extinction, scattering=medium.scattering, fit_range=fit_range
    )


def saa_table(
    medium: Medium,
    bins: PlaneBins,
    distances: ArrayLike,
    *,
    fit_range: tuple[float, float] | None,
    window: float | None = None,
    angles: saa.Angles = "sphere",
) -> xr.Dataset:
    """The SAA's widths and attenuation on the Monte Carlo's ``bins`` (mm) at ``distances`` (mm).

    Over ``distance``, mm: ``fwhm`` (with ``fwhm_reason``), ``r2`` of the binned profile, ``r2_cone``
    (within ``|z| <= distance``), ``r2_exact`` (unbinned closed form), ``r50``, ``r90``; scalar
    ``c_eff_over_c`` (NaN without ``fit_range``) with ``attenuation_reason``.
    """
    d = np.atleast_1d(np.asarray(distances, dtype=np.float64))
    zz = np.asarray(bins.z, dtype=np.float64)
    profiles = saa_profiles(medium, bins, d, window=window, angles=angles)
    widths = [fwhm(zz, p) for p in profiles]
    moments = [radial_second_moment(zz, p) for p in profiles]
    cone = [radial_second_moment(zz, p, window=float(v)) for p, v in zip(profiles, d, strict=True)]
    if fit_range is not None and fit_range[0] < fit_range[1]:
        att = saa_attenuation(
            medium, bins.x, axis_radius=bins.axis_radius, fit_range=fit_range, angles=angles
        )
        ratio, reason = att.ratio, att.reason
    else:
        ratio, reason = Estimate.failed("no attenuation fit range"), "no attenuation fit range"
    mm = {"units": "mm"}
    dim = ("distance",)
    return xr.Dataset(
        {
            "fwhm": (dim, np.array([e.value for e in widths]), mm),
            "fwhm_reason": (dim, np.array([e.reason for e in widths], dtype=object)),
            "r2": (dim, np.array([e.value for e in moments]), mm),
            "r2_cone": (dim, np.array([e.value for e in cone]), mm),
            "r2_exact": (dim, saa.second_moment_radius(medium, d, angles=angles), mm),
            "r50": (dim, np.array([saa.encircled_radius(medium, v, 0.5, angles=angles) for v in d]), mm),
            "r90": (dim, np.array([saa.encircled_radius(medium, v, 0.9, angles=angles) for v in d]), mm),
            "c_eff_over_c": ((), ratio.value),
            "attenuation_reason": ((), reason),
        },
        coords={"distance": ("distance", d, mm)},
        attrs={"angles": angles, "theory": "small-angle approximation, mspsf.model.small_angle"},
    )


def saa_table_for_dataset(
    ds: xr.Dataset,
    distances: ArrayLike,
    *,
    fit_range: tuple[float, float] | None = None,
    angles: saa.Angles = "sphere",
) -> xr.Dataset:
    """:func:`saa_table` for a Monte Carlo dataset's medium and bins; ``fit_range`` (mm) defaults to
    :func:`mspsf.validate.attenuation.scene_fit_range`."""
    tank = json.loads(ds.attrs["tank"]) if isinstance(ds.attrs["tank"], str) else dict(ds.attrs["tank"])
    medium = Medium.from_dict(tank["medium"])
    if fit_range is None:
        c = medium.extinction
        fit_range = scene_fit_range(c, float(tank["length"])) if c > 0 else None
    return saa_table(medium, PlaneBins.of_dataset(ds), distances, fit_range=fit_range, angles=angles)


def relative_error(measured: ArrayLike, predicted: ArrayLike) -> NDArray[np.float64]:
    """``(measured - predicted) / measured``, the sweep's sign convention (NaN where not finite)."""
    m = np.asarray(measured, dtype=np.float64)
    p = np.asarray(predicted, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.isfinite(m) & (m != 0), (m - p) / m, math.nan)
