"""Widths and the s0/k fit from a run's radial tallies, with delete-one jackknife intervals over batches.

Reads a run's dataset (radial variables ``(batch, order, r, x)``) and returns the widths of the
batch-mean profile at each distance and the s0/k fit of the smooth-core FWHM, its interval the jackknife
of the whole chain. Lengths in mm, s0 in mean free paths; method: docs/validation.md, docs/estimators.md.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from mspsf.scene import Medium
from mspsf.validate.batched import fit_errors
from mspsf.validate.estimate import estimate_columns
from mspsf.validate.jackknife import jackknife_table
from mspsf.validate.options import DEFAULT_ERROR_FLOOR, DEFAULT_MIN_MFP, FitWeights
from mspsf.validate.radial import fwhm_conditioning, fwhm_smooth, radial_estimators
from mspsf.validate.radial_profiles import ORDERS, radial_profiles
from mspsf.validate.shift_factor import (
    ShiftFactorFit,
    fit_shift_factor,
    raw_spread_variance,
    with_refit_intervals,
)

__all__ = [
    "RADIAL_WIDTH_STATISTICS",
    "FwhmCurve",
    "RadialOptions",
    "radial_edges",
    "radial_fwhm_curve",
    "radial_profiles_from_dataset",
    "radial_shift_factor",
    "radial_widths_from_dataset",
]

RADIAL_WIDTH_STATISTICS = ("fwhm_smooth", "rms_radius", "r50", "r90")
"""The widths (mm) reported per distance; ``fwhm_naive`` can be asked for by name."""


@dataclass(frozen=True)
class RadialOptions:
    """What a radial width means: the tally variable, the orders, the interval level, the s0/k fit.

    ``variable``: ``"radial_slice"`` (the paper's direction-filtered density), ``"radial_slice_track_length"``
    or ``"radial_fluence"``; ``orders`` a key of :data:`~mspsf.validate.radial_profiles.ORDERS`;
    ``relative_error_floor`` (1) the model error of each FWHM in the fit; ``weights`` ``"relative"``
    (floor x FWHM) or ``"statistical"`` (jackknife error, floor in quadrature); ``min_mfp`` start of the
    fit range (mean free paths). ValueError for bad orders, level or floor.
    """

    variable: str = "radial_slice"
    orders: str = "scattered"
    level: float = 0.95
    relative_error_floor: float = DEFAULT_ERROR_FLOOR
    min_mfp: float = DEFAULT_MIN_MFP
    weights: FitWeights = "relative"

    def __post_init__(self) -> None:
        if self.orders not in ORDERS:
            raise ValueError(f"orders = {self.orders!r} is not valid; valid: {', '.join(ORDERS)}")
        if not 0.0 < self.level < 1.0:
            raise ValueError(f"level = {self.level!r} is outside the valid range 0 < level < 1")
        if not (math.isfinite(self.relative_error_floor) and self.relative_error_floor >= 0):
            raise ValueError(f"relative_error_floor = {self.relative_error_floor!r}; valid range: >= 0")

    @property
    def label(self) -> str:
        """A short name for tables: ``"radial_slice, scattered orders"``."""
        return f"{self.variable}, {self.orders} orders"


def radial_edges(ds: xr.Dataset) -> NDArray[np.float64]:
    """The annulus edges (mm) of a dataset with radial tallies."""
    if "r" not in ds.coords:
        raise ValueError(
            "dataset has no radial tallies (no 'r' coordinate); run with tallies=['radial', ...]"
        )
    return np.arange(ds.sizes["r"] + 1) * float(ds.attrs["dr_mm"])


def radial_profiles_from_dataset(
    ds: xr.Dataset, distances: Sequence[float], options: RadialOptions = RadialOptions()
) -> NDArray[np.float64]:
    """Per-batch radial profiles at ``distances`` (mm): shape (batches, n_distances, nr)."""
    if options.variable not in ds:
        raise ValueError(
            f"variable {options.variable!r} is not in the dataset; radial variables present: "
            f"{sorted(v for v in ds.data_vars if str(v).startswith('radial'))}"
        )
    tally = ds[options.variable].transpose("batch", "order", "r", "x").values
    return radial_profiles(tally, ds["x"].values, list(distances), orders=options.orders)


def radial_widths_from_dataset(
    ds: xr.Dataset,
    distances: Sequence[float],
    options: RadialOptions = RadialOptions(),
    statistics: Sequence[str] = RADIAL_WIDTH_STATISTICS,
) -> xr.Dataset:
    """Widths (mm) at ``distances`` (mm) with jackknife intervals, and the FWHM's conditioning.

    ``<stat>``, ``_low``, ``_high``, ``_stderr``, ``_reason`` per statistic on ``distance``;
    ``fwhm_shift_bins``, ``fwhm_ill_conditioned``, ``fwhm_conditioning`` (the report's sentence) of the
    batch-mean profile; attrs ``confidence_level``, ``interval_method`` as ``width_quantities`` reads them.
    """
    edges = radial_edges(ds)
    profiles = radial_profiles_from_dataset(ds, distances, options)
    table = jackknife_table(profiles, radial_estimators(edges, statistics), level=options.level)
    data: dict[str, tuple] = {}
    for stat, column in table.items():
        data.update(estimate_columns(stat, column.estimates))
    conditioning = [fwhm_conditioning(edges, mean) for mean in profiles.mean(axis=0)]
    for name in ("shift_bins", "ill_conditioned", "reason"):
        column_name = "fwhm_conditioning" if name == "reason" else f"fwhm_{name}"
        data[column_name] = ("distance", np.array([getattr(c, name) for c in conditioning]))
    return xr.Dataset(
        data,
        coords={"distance": ("distance", np.asarray(distances, dtype=float), {"units": "mm"})},
        attrs={
            "variable": options.variable,
            "orders": options.orders,
            "interval": f"delete-one jackknife over {profiles.shape[0]} batches, Student t, {options.level}",
            "confidence_level": options.level,
            "interval_method": "jackknife-t",
            "units": "mm",
        },
    )


@dataclass(frozen=True, eq=False)
class FwhmCurve:
    """The smooth-core FWHM (mm) at each distance (mm), its jackknife error and replicates (batches,
    n_distances; empty when not computed); ``stderr``, ``low``, ``high`` NaN where a replicate failed.
    """

    distance: NDArray[np.float64]
    value: NDArray[np.float64]
    replicates: NDArray[np.float64]
    stderr: NDArray[np.float64]
    low: NDArray[np.float64]
    high: NDArray[np.float64]
    options: RadialOptions


def radial_fwhm_curve(
    ds: xr.Dataset, distances: ArrayLike, options: RadialOptions = RadialOptions(), *, replicates: bool = True
) -> FwhmCurve:
    """The smooth-core FWHM curve at ``distances`` (mm); ``replicates=False``: central values, NaN errors."""
    edges = radial_edges(ds)
    d = np.asarray(distances, dtype=np.float64)
    profiles = radial_profiles_from_dataset(ds, d, options)
    fwhm = functools.partial(fwhm_smooth, edges)
    column = jackknife_table(profiles, {"fwhm": fwhm}, level=options.level, replicates=replicates)["fwhm"]
    low, high = (np.array([getattr(e, name) for e in column.estimates]) for name in ("low", "high"))
    return FwhmCurve(d, column.values, column.replicates, column.stderr, low, high, options)


def radial_shift_factor(
    curve: FwhmCurve,
    medium: Medium,
    *,
    weights_from: FwhmCurve | None = None,
    theta2: float | None = None,
) -> ShiftFactorFit:
    """The s0/k fit of ``FWHM = 2.35482 sqrt(k w1^2(S - s0/b))`` to a smooth-core FWHM curve.

    Errors from the jackknife errors of ``weights_from`` (else ``curve``) under ``options.weights``; with
    neither (one batch) unweighted, no intervals. ``s0_interval``, ``k_interval``: jackknife of the refits
    on every delete-one replicate. ``theta2`` (rad^2) defaults to the phase function's mean square angle.
    """
    from mspsf.model import mean_square_angle

    options = curve.options
    alone = weights_from is None and curve.replicates.shape[0] == 0
    se = (weights_from or curve).stderr
    err = None if alone else fit_errors(se, curve.value, options.relative_error_floor, options.weights)
    th2 = mean_square_angle(medium.phase) if theta2 is None else theta2
    w1 = raw_spread_variance(medium.absorption, medium.scattering, th2)
    fit = fit_shift_factor(
        curve.distance, curve.value, err, scattering=medium.scattering, w1_squared=w1, options=options
    )
    if alone:
        return fit.without_batch_intervals(
            "no interval: the curve has no leave-one-out replicates (one batch)"
        )
    if not fit.ok or curve.replicates.shape[0] == 0:
        return fit
    note = f"fit of the smooth-core FWHM of {options.label}"
    return with_refit_intervals(fit, curve.distance, curve.replicates, err, note=note, options=options)
