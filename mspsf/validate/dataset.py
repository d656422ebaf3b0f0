"""Thin xarray wrappers: a Monte Carlo run's dataset in, profiles, width tables and fits out.

The dataset (one run, or seed batches along a leading ``batch`` dimension) has bin-centre coordinates
``x`` (along the beam) and ``z`` (lateral) in mm; (z, x) variables ``slice`` (event density within
``max_angle_deg`` of +x in the laser plane, per launched photon per mm^3; Premoze et al. 2004, section
3.3), ``fluence_uncollided`` and ``fluence_scattered`` (1/mm^2 per unit launched power); (x) variables
``axis`` (energy density on the beam axis) and ``axis_uncollided``; derived ``fluence_total`` and
``axis_scattered`` (:data:`DERIVED`); the attribute ``tank`` (JSON of :meth:`mspsf.scene.Tank.to_dict`).
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from mspsf.scene import Medium
from mspsf.validate.attenuation import AttenuationFit, FitRange
from mspsf.validate.batched import (
    WIDTH_STATISTICS,
    attenuation_from_batches,
    shift_factor_from_profiles,
    width_table,
)
from mspsf.validate.options import SlabOptions
from mspsf.validate.profiles import DEFAULT_WINDOW_BINS, cross_sections
from mspsf.validate.shift_factor import ShiftFactorFit, W1Squared

__all__ = [
    "attenuation_from_dataset",
    "default_distances",
    "medium_from_dataset",
    "profiles_from_dataset",
    "shift_factor_from_dataset",
    "tally",
    "widths_from_dataset",
]

DERIVED = {
    "fluence_total": (("fluence_uncollided", "fluence_scattered"), 1.0),
    "axis_scattered": (("axis", "axis_uncollided"), -1.0),
}
"""Variables computed from others when the dataset lacks them: name -> ((first, second), sign)."""


def medium_from_dataset(ds: xr.Dataset) -> Medium:
    """The :class:`~mspsf.scene.Medium` recorded in ``ds.attrs["tank"]`` (a JSON string or a dict).

    >>> from mspsf.validate.examples import example_dataset
    >>> medium_from_dataset(example_dataset()).scattering  # 1/mm
    0.4611
    """
    if "tank" not in ds.attrs:
        raise ValueError("ds has no 'tank' attribute; expected the JSON of Tank.to_dict()")
    tank = ds.attrs["tank"]
    data = json.loads(tank) if isinstance(tank, (str, bytes)) else dict(tank)
    return Medium.from_dict(data["medium"])


def _variable(ds: xr.Dataset, variable: str) -> xr.DataArray:
    if variable in DERIVED and variable not in ds:
        (first, second), sign = DERIVED[variable]
        for name in (first, second):
            if name not in ds:
                raise ValueError(f"variable = {variable!r} needs {name!r}, which ds does not have")
        return ds[first] + sign * ds[second]
    if variable not in ds:
        raise ValueError(
            f"variable = {variable!r} is not in ds; it has {sorted(ds.data_vars)} "
            f"(+ derived {sorted(DERIVED)})"
        )
    return ds[variable]


def tally(
    ds: xr.Dataset, variable: str = "slice"
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``(values, x, z)`` of a (batch?, z, x) variable: values (n_batches, nz, nx) (no ``batch``: 1), mm.

    >>> from mspsf.validate.examples import example_dataset
    >>> values, x, z = tally(example_dataset(), "fluence_total")
    >>> values.shape, x[0], z[0]
    ((4, 481, 60), np.float64(0.5), np.float64(-60.0))
    """
    da = _variable(ds, variable)
    dims = set(da.dims)
    if not {"z", "x"} <= dims or not dims <= {"batch", "z", "x"}:
        raise ValueError(f"variable {variable!r} has dims {da.dims}; expected ('batch',) 'z', 'x'")
    if "batch" not in dims:
        da = da.expand_dims("batch")
    da = da.transpose("batch", "z", "x")
    return (
        np.asarray(da.values, dtype=np.float64),
        da["x"].values.astype(np.float64),
        da["z"].values.astype(np.float64),
    )


def default_distances(x: ArrayLike, window: float | None = None) -> NDArray[np.float64]:
    """Centres (mm) of consecutive, non-overlapping windows along ``x`` (``window`` mm, default 3 bins).

    >>> default_distances(np.arange(10.0) + 0.5)
    array([1.5, 4.5, 7.5])
    """
    xx = np.asarray(x, dtype=np.float64)
    dx = float(np.median(np.diff(xx)))
    step = DEFAULT_WINDOW_BINS if window is None else max(1, round(float(window) / dx))
    return xx[step // 2 :: step][: max(1, (xx.size - step // 2) // step)]


def profiles_from_dataset(
    ds: xr.Dataset, distances: ArrayLike, *, variable: str = "slice", window: float | None = None
) -> xr.DataArray:
    """Cross-section profiles at ``distances`` (mm), averaged over ``window`` (full width, mm; default 3
    bins): dims (batch, distance, z), a ``reason`` coordinate ("" or why that distance has none).

    >>> from mspsf.validate.examples import example_dataset
    >>> prof = profiles_from_dataset(example_dataset(), [30.5, 99.0])
    >>> prof.dims, list(prof["reason"].values)
    (('batch', 'distance', 'z'), ['', 'distance 99 mm is outside the tally x range [0, 60] mm'])
    """
    values, x, z = tally(ds, variable)
    d = np.asarray(distances, dtype=np.float64)
    prof, reasons = cross_sections(values, x, z, d, window=window)
    return xr.DataArray(
        prof,
        dims=("batch", "distance", "z"),
        coords={
            "distance": ("distance", d, {"units": "mm"}),
            "z": ("z", z, {"units": "mm"}),
            "reason": ("distance", np.array(reasons, dtype=object)),
        },
        attrs={"variable": variable, "window_mm": window if window is not None else "3 bins"},
        name=variable,
    )


def _profiles_at(
    ds: xr.Dataset, distances: ArrayLike | None, variable: str, window: float | None
) -> xr.DataArray:
    """:func:`profiles_from_dataset` at ``distances`` (mm), or at :func:`default_distances`."""
    at = default_distances(ds["x"].values, window) if distances is None else distances
    return profiles_from_dataset(ds, at, variable=variable, window=window)


def widths_from_dataset(
    ds: xr.Dataset,
    distances: ArrayLike | None = None,
    *,
    variable: str = "slice",
    statistics: tuple[str, ...] = WIDTH_STATISTICS,
    options: SlabOptions = SlabOptions(),
) -> xr.Dataset:
    """:func:`mspsf.validate.batched.width_table` of the profiles at ``distances`` (mm; default
    :func:`default_distances`), averaged over ``options.window``; attrs add variable, window_mm, tank.

    >>> from mspsf.validate.examples import example_dataset
    >>> t = widths_from_dataset(example_dataset(), [40.5], options=SlabOptions(window=1.0))
    >>> round(t.fwhm.item(), 1), round(t.gaussian_sigma.item(), 1)  # known sigma(40.5 mm) = 7.61 mm
    (17.9, 7.6)
    """
    prof = _profiles_at(ds, distances, variable, options.window)
    table = width_table(
        prof["z"].values,
        prof.values,
        prof["distance"].values,
        reasons=[str(r) for r in prof["reason"].values],
        statistics=statistics,
        options=options,
    )
    table.attrs.update(variable=variable, window_mm=prof.attrs["window_mm"])
    if "tank" in ds.attrs:
        table.attrs["tank"] = (
            ds.attrs["tank"] if isinstance(ds.attrs["tank"], str) else json.dumps(ds.attrs["tank"])
        )
    return table


def _w1_for(medium: Medium, theta2: float | None) -> W1Squared:
    from mspsf.model import mean_square_angle
    from mspsf.validate.shift_factor import raw_spread_variance

    t2 = mean_square_angle(medium.phase) if theta2 is None else theta2
    return raw_spread_variance(medium.absorption, medium.scattering, float(t2))


def shift_factor_from_dataset(
    ds: xr.Dataset,
    distances: ArrayLike | None = None,
    *,
    variable: str = "slice",
    w1_squared: W1Squared | None = None,
    theta2: float | None = None,
    fit_range: tuple[float, float] | None = None,
    options: SlabOptions = SlabOptions(),
) -> ShiftFactorFit:
    """The s0/k fit (:func:`mspsf.validate.batched.shift_factor_from_profiles`) of a dataset.

    b and a from ``ds.attrs["tank"]`` (ValueError for b = 0); without ``w1_squared``, the raw variance of
    Premoze et al. 2004, eq. 1 with ``theta2`` (default: eq. 2's exact moment, 0.2433 for HG g = 0.9).

    >>> from mspsf.validate.examples import example_dataset
    >>> fit = shift_factor_from_dataset(example_dataset(), options=SlabOptions(window=1.0))
    >>> round(fit.s0.value, 1), round(fit.k.value, 2), fit.s0_interval.method
    (8.0, 0.67, 'jackknife-t')
    """
    medium = medium_from_dataset(ds)
    if medium.scattering <= 0:
        raise ValueError("the dataset's medium has scattering = 0; the shift/factor fit needs b > 0")
    prof = _profiles_at(ds, distances, variable, options.window)
    w1 = w1_squared if w1_squared is not None else _w1_for(medium, theta2)
    return shift_factor_from_profiles(
        prof["distance"].values,
        prof["z"].values,
        prof.values,
        scattering=medium.scattering,
        w1_squared=w1,
        fit_range=fit_range,
        options=options,
    )


def attenuation_from_dataset(
    ds: xr.Dataset,
    *,
    variable: str = "axis",
    fit_range: FitRange | None = None,
    options: SlabOptions = SlabOptions(),
) -> AttenuationFit:
    """The c_eff fit (:func:`mspsf.validate.batched.attenuation_from_batches`) of a (batch?, x)
    ``variable``; c = a + b from ``ds.attrs["tank"]``.

    >>> from mspsf.validate.examples import example_dataset
    >>> fit = attenuation_from_dataset(example_dataset(c_eff=0.45 * 0.4614))
    >>> round(fit.ratio.value, 2), fit.fit_range
    (0.45, (7.5, 40.5))
    """
    medium = medium_from_dataset(ds)
    da = _variable(ds, variable)
    dims = set(da.dims)
    if "x" not in dims or not dims <= {"batch", "x"}:
        raise ValueError(f"variable {variable!r} has dims {da.dims}; expected ('batch',) 'x'")
    if "batch" not in dims:
        da = da.expand_dims("batch")
    da = da.transpose("batch", "x")
    c = medium.extinction
    if not math.isfinite(c) or c <= 0:
        raise ValueError("the dataset's medium has extinction = 0; the attenuation fit needs c > 0")
    return attenuation_from_batches(
        da["x"].values,
        da.values,
        extinction=c,
        scattering=medium.scattering if medium.scattering > 0 else None,
        fit_range=fit_range,
        options=options,
    )
