"""Batched analysis: tallies with a leading seed-batch axis in, estimates with intervals out.

Statistics are computed on the batch mean, intervals from the delete-one replicate means
(:mod:`mspsf.validate.jackknife`); refits keep the central fit's range and weights (``docs/estimators.md``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.attenuation import AttenuationFit, FitRange, fit_attenuation
from mspsf.validate.estimate import Estimate, estimate_columns
from mspsf.validate.gaussian_core import gaussian_fit
from mspsf.validate.half_maximum import fwhm
from mspsf.validate.jackknife import (
    MIN_BATCHES,
    Statistic,
    jackknife_estimate,
    jackknife_table,
    replicate_means,
    too_few_batches,
)
from mspsf.validate.options import FitWeights, SlabOptions
from mspsf.validate.profiles import check_axis
from mspsf.validate.quantities import FWHM, quantity_name
from mspsf.validate.rms import rms_width
from mspsf.validate.shift_factor import ShiftFactorFit, W1Squared, fit_shift_factor, with_refit_intervals

__all__ = [
    "WIDTH_STATISTICS",
    "attenuation_from_batches",
    "fit_errors",
    "shift_factor_from_profiles",
    "width_quantities",
    "width_table",
]

WIDTH_STATISTICS = ("fwhm", "gaussian_sigma", "rms_width", "missed_fraction")
"""Statistics :func:`width_table` can compute; units mm, mm, mm and dimensionless."""
_UNITS = {"fwhm": "mm", "gaussian_sigma": "mm", "rms_width": "mm", "missed_fraction": "1"}


def _with_batch_axis(array: ArrayLike, name: str, core_ndim: int) -> NDArray[np.float64]:
    a = np.asarray(array, dtype=np.float64)
    if a.ndim == core_ndim:
        return a[np.newaxis]
    if a.ndim == core_ndim + 1 and a.shape[0] >= 1:
        return a
    raise ValueError(
        f"{name} has shape {a.shape}; expected {core_ndim} axes, or {core_ndim + 1} with batches first"
    )


def fit_errors(
    stderr: NDArray[np.float64], fwhm: NDArray[np.float64], floor: float, weights: FitWeights
) -> NDArray[np.float64]:
    """The error (mm) of each FWHM in the s0/k fit: ``hypot(stderr, floor fwhm)`` for ``"statistical"``,
    ``floor fwhm`` for ``"relative"`` (floor > 0); NaN where ``stderr`` is NaN; else ValueError.

    >>> fit_errors(np.array([1.0, np.nan]), np.array([10.0, 20.0]), 0.1, "relative").tolist()
    [1.0, nan]
    """
    if floor < 0:
        raise ValueError(f"relative_error_floor = {floor!r} is negative; valid range: >= 0")
    if weights == "statistical":
        return np.hypot(stderr, floor * fwhm)
    if weights != "relative":
        raise ValueError(f"weights = {weights!r} is not valid; valid: 'statistical', 'relative'")
    if not floor > 0:
        raise ValueError("weights = 'relative' needs relative_error_floor > 0 (it is each point's error)")
    return np.where(np.isfinite(stderr), floor * fwhm, np.nan)


_GAUSSIAN_FIELDS = {"gaussian_sigma": "sigma", "missed_fraction": "missed_fraction"}


def slab_estimators(
    z: NDArray[np.float64], statistics: Sequence[str], options: SlabOptions
) -> dict[str | tuple[str, ...], Statistic]:
    """The width estimators (by name, for :func:`mspsf.validate.jackknife.jackknife_table`) of a profile
    on bin centres ``z`` (mm); the Gaussian core's two statistics come from one fit."""
    chosen: dict[str | tuple[str, ...], Statistic] = {}
    if "fwhm" in statistics:
        chosen["fwhm"] = functools.partial(fwhm, z, peak=options.peak)
    if "rms_width" in statistics:
        chosen["rms_width"] = functools.partial(
            rms_width, z, window=options.rms_window, center=options.center
        )
    gaussian = tuple(s for s in statistics if s in _GAUSSIAN_FIELDS)
    if gaussian:

        def core(profile: NDArray[np.float64]) -> tuple[Estimate, ...]:
            fit = gaussian_fit(z, profile, options=options)
            return tuple(getattr(fit, _GAUSSIAN_FIELDS[s]) for s in gaussian)

        chosen[gaussian] = core
    return chosen


def width_table(
    z: ArrayLike,
    profiles: ArrayLike,
    distances: ArrayLike,
    *,
    reasons: Sequence[str] | None = None,
    statistics: Sequence[str] = WIDTH_STATISTICS,
    options: SlabOptions = SlabOptions(),
) -> xr.Dataset:
    """Widths of cross-section profiles at several distances, with jackknife intervals over seed batches.

    ``z`` (mm) bin centres; ``profiles`` (n_batches, n_distances, nz) or (n_distances, nz); ``distances``
    (mm); ``reasons`` (optional, per distance, from ``cross_sections``) replace the generic NaN reasons.
    A Dataset on ``distance``: per statistic ``s``, ``s_low``, ``s_high``, ``s_stderr``, ``s_reason``, with
    units and settings as attributes; one batch: no intervals, a reason. ValueError for bad shapes or names.

    >>> z = np.linspace(-10, 10, 81)
    >>> batches = np.random.default_rng(0).normal(np.exp(-(z**2) / 8), 0.01, size=(20, 1, z.size))
    >>> t = width_table(z, batches, [30.0], statistics=["fwhm"])  # sigma = 2 mm
    >>> bool(abs(t.fwhm.item() - 2.35482 * 2) < 0.05), t.fwhm.attrs["units"]
    (True, 'mm')
    """
    zz = check_axis("z", z, min_size=3)
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim != 1:
        raise ValueError(f"distances has shape {d.shape}; expected a 1-D array in mm")
    p = _with_batch_axis(profiles, "profiles", 2)
    if p.shape[1:] != (d.size, zz.size):
        raise ValueError(
            f"profiles has shape {p.shape}; expected (n_batches, {d.size}, {zz.size}) for "
            f"{d.size} distances and {zz.size} z bins"
        )
    unknown = [s for s in statistics if s not in WIDTH_STATISTICS]
    if unknown or not statistics:
        raise ValueError(f"statistics = {list(statistics)!r} is not valid; choose from {WIDTH_STATISTICS}")
    if reasons is not None and len(reasons) != d.size:
        raise ValueError(f"reasons has {len(reasons)} entries; expected one per distance ({d.size})")
    level = options.level
    table = jackknife_table(p, slab_estimators(zz, statistics, options), level=level)
    nb = p.shape[0]
    data: dict[str, tuple[str, np.ndarray, dict]] = {}
    for stat in statistics:
        estimates = [
            Estimate.failed(reasons[i]) if reasons is not None and reasons[i] else e
            for i, e in enumerate(table[stat].estimates)
        ]
        data.update(estimate_columns(stat, estimates, {"units": _UNITS[stat]}))
    return xr.Dataset(
        {name: xr.Variable(*spec) for name, spec in data.items()},
        coords={"distance": ("distance", d, {"units": "mm", "long_name": "distance from the entry face"})},
        attrs={
            "confidence_level": level,
            "interval_method": "jackknife-t" if nb >= MIN_BATCHES else "none",
            "n_batches": nb,
            "gaussian_floor": options.gaussian_floor,
            "peak": options.peak,
            "rms_window_mm": "none" if options.rms_window is None else options.rms_window,
            "center_mm": "fitted" if options.center is None else options.center,
        },
    )


def width_quantities(
    table: xr.Dataset, *, scattering: float, statistic: str = "fwhm", name: str = FWHM
) -> dict[str, Estimate]:
    """``{"fwhm[b=...,x=...]": Estimate}`` from a :func:`width_table`, for the regression check.

    >>> cols = {"fwhm": 2.0, "fwhm_low": 1.9, "fwhm_high": 2.1, "fwhm_stderr": 0.05, "fwhm_reason": ""}
    >>> t = xr.Dataset({k: ("distance", [v]) for k, v in cols.items()}, coords={"distance": [50.0]},
    ...                attrs={"confidence_level": 0.95, "interval_method": "jackknife-t"})
    >>> list(width_quantities(t, scattering=0.4611))
    ['fwhm[b=0.4611,x=50]']
    """
    if statistic not in table:
        raise ValueError(f"statistic = {statistic!r} is not in the table; it has {sorted(table.data_vars)}")
    level = float(table.attrs.get("confidence_level", math.nan))
    method = str(table.attrs.get("interval_method", ""))
    out = {}
    for i, x in enumerate(table["distance"].values):
        value = float(table[statistic].values[i])
        reason = str(table[f"{statistic}_reason"].values[i]) if f"{statistic}_reason" in table else ""
        low = float(table[f"{statistic}_low"].values[i]) if f"{statistic}_low" in table else math.nan
        high = float(table[f"{statistic}_high"].values[i]) if f"{statistic}_high" in table else math.nan
        stderr = float(table[f"{statistic}_stderr"].values[i]) if f"{statistic}_stderr" in table else math.nan
        has = math.isfinite(low) and math.isfinite(high)
        est = Estimate(
            value,
            low,
            high,
            stderr=stderr,
            level=level if has else math.nan,
            method=method if has else "",
            reason=reason if reason else ("" if math.isfinite(value) else "value is NaN"),
        )
        out[quantity_name(name, b=scattering, x=float(x))] = est
    return out


def shift_factor_from_profiles(
    distance: ArrayLike,
    z: ArrayLike,
    profiles: ArrayLike,
    *,
    scattering: float,
    w1_squared: W1Squared,
    fit_range: tuple[float, float] | None = None,
    options: SlabOptions = SlabOptions(),
) -> ShiftFactorFit:
    """The s0/k fit of the FWHMs of batch-mean profiles, with jackknife intervals over the batches.

    ``distance``, ``z`` (mm); ``profiles`` (n_batches, n_distances, nz) or (n_distances, nz). Each FWHM's
    :func:`fit_errors` weights the fit if ``options.fit_weighted``; each delete-one replicate is refitted
    (one batch: no intervals, a reason). Model, range: :func:`mspsf.validate.shift_factor.fit_shift_factor`.

    >>> from mspsf.validate.examples import example_dataset
    >>> from mspsf.validate.profiles import cross_sections
    >>> ds = example_dataset()
    >>> x, z = ds.x.values, ds.z.values
    >>> profiles, _ = cross_sections(ds.slice.values, x, z, x, window=0.0)
    >>> w1sq = lambda s: 0.4611 * 0.2433 * s**3 / (16 * (1 + s**2 * 0.0003 * 0.4611 * 0.2433 / 12))
    >>> fit = shift_factor_from_profiles(x, z, profiles, scattering=0.4611, w1_squared=w1sq)
    >>> round(fit.s0.value, 1), round(fit.k.value, 2), fit.n_points
    (8.0, 0.67, 38)
    """
    zz = check_axis("z", z, min_size=3)
    s = np.asarray(distance, dtype=np.float64)
    p = _with_batch_axis(profiles, "profiles", 2)
    if s.ndim != 1 or p.shape[1:] != (s.size, zz.size):
        raise ValueError(
            f"profiles has shape {p.shape}; expected (n_batches, {s.size}, {zz.size}) for distance "
            f"of shape {s.shape} and {zz.size} z bins"
        )
    widths = jackknife_table(p, {"fwhm": functools.partial(fwhm, zz, peak=options.peak)}, level=options.level)
    central_fwhm = widths["fwhm"].values
    kwargs = {"scattering": scattering, "w1_squared": w1_squared, "options": options}
    if widths["fwhm"].replicates.shape[0] == 0:
        fit = fit_shift_factor(s, central_fwhm, None, fit_range=fit_range, **kwargs)
        return fit.without_batch_intervals(too_few_batches(p.shape[0]))
    err = fit_errors(widths["fwhm"].stderr, central_fwhm, options.relative_error_floor, options.weights)
    if not options.fit_weighted:
        err = None
    fit = fit_shift_factor(s, central_fwhm, err, fit_range=fit_range, **kwargs)
    return with_refit_intervals(fit, s, widths["fwhm"].replicates, err, options=options) if fit.ok else fit


def attenuation_from_batches(
    distance: ArrayLike,
    energy: ArrayLike,
    *,
    extinction: float,
    scattering: float | None = None,
    fit_range: FitRange | None = None,
    options: SlabOptions = SlabOptions(),
) -> AttenuationFit:
    """The c_eff fit of the batch-mean axial energy density, with its jackknife interval over batches.

    ``distance`` (mm); ``energy`` (n_batches, nx) or (nx,), weighted by its standard error of the mean if
    ``options.attenuation_weighted``; one batch: no intervals, a reason. Model: :func:`fit_attenuation`.

    >>> x = np.arange(0.0, 60.0)
    >>> e = np.exp(-0.2 * x) * np.random.default_rng(3).normal(1.0, 0.02, size=(16, x.size))
    >>> fit = attenuation_from_batches(x, e, extinction=0.4614)
    >>> bool(fit.c_eff_interval.low < 0.2 < fit.c_eff_interval.high)
    True
    """
    x = np.asarray(distance, dtype=np.float64)
    e = _with_batch_axis(energy, "energy", 1)
    if x.ndim != 1 or e.shape[1:] != x.shape:
        raise ValueError(f"energy has shape {e.shape}; expected (n_batches, {x.size}) matching distance")
    nb = e.shape[0]
    kwargs = {"extinction": extinction, "scattering": scattering, "options": options}
    mean = e.mean(axis=0)
    if nb < MIN_BATCHES:
        fit = fit_attenuation(x, mean, None, fit_range=fit_range, **kwargs)
        reason = fit.reason or too_few_batches(nb)
        return replace(
            fit,
            c_eff_interval=Estimate(fit.c_eff.value, reason=reason),
            ratio_interval=Estimate(fit.ratio.value, reason=reason),
        )
    err = e.std(axis=0, ddof=1) / math.sqrt(nb) if options.attenuation_weighted else None
    fit = fit_attenuation(x, mean, err, fit_range=fit_range, **kwargs)
    if not fit.ok:
        return fit
    c_eff = np.array(
        [
            fit_attenuation(x, m, err, fit_range=fit.fit_range, **kwargs).c_eff.value
            for m in replicate_means(e)
        ]
    )
    boot = jackknife_estimate(fit.c_eff.value, c_eff, level=options.level)
    c = float(extinction)
    return replace(fit, c_eff_interval=boot, ratio_interval=boot.scaled(1.0 / c))
