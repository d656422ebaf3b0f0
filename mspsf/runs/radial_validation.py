"""The radial estimators in the validation run: widths, s0/k fits, the first order in or out, convergence.

The run's default estimators (``radial_slice``, ``radial_fluence``; docs/validation.md); names carry the
variable, e.g. ``fwhm_core_radial_slice[b=0.2,x=120]``. Lengths in mm.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import xarray as xr

from mspsf import validate as va
from mspsf.scene import Medium
from mspsf.validate.radial import RADIAL_STATISTICS, fwhm_naive
from mspsf.validate.radial_analysis import (
    RadialOptions,
    radial_edges,
    radial_fwhm_curve,
    radial_profiles_from_dataset,
    radial_shift_factor,
    radial_widths_from_dataset,
)
from mspsf.validate.shift_factor import ShiftFactorFit

__all__ = ["RADIAL_VARIABLES", "RadialResult", "radial_convergence", "radial_results"]

RADIAL_VARIABLES = {
    "radial_slice": "direction-filtered event density (the paper's quantity), radial",
    "radial_fluence": "fluence, radial",
}
"""The radial variables the validation measures, with a label for tables."""
QUANTITY_PREFIX = {"fwhm_smooth": "fwhm_core", "rms_radius": "rms_radius", "r50": "r50", "r90": "r90"}
"""Quantity names of the width statistics (``fwhm_core``: FWHM of the fitted smooth core)."""


@dataclass(frozen=True)
class RadialResult:
    """The radial analysis of one b: checked quantities, fits, FWHM curves and the first-order table."""

    measured: dict[str, va.Estimate]
    fits: dict[str, ShiftFactorFit]
    curves: xr.Dataset
    first_order_rows: list[dict]
    width_rows: list[dict]


def _naive_fwhm(ds: xr.Dataset, distances: Sequence[float], orders: str) -> list[float]:
    edges = radial_edges(ds)
    mean = radial_profiles_from_dataset(ds, distances, RadialOptions(orders=orders)).mean(axis=0)
    return [fwhm_naive(edges, p).value for p in mean]


def radial_results(
    main: xr.Dataset, medium: Medium, check_distances: Sequence[float], fwhm_distances: Sequence[float]
) -> RadialResult:
    """Widths at ``check_distances``, FWHM curves at ``fwhm_distances`` and the s0/k fits (mm)."""
    b = medium.scattering
    measured: dict[str, va.Estimate] = {}
    fits: dict[str, ShiftFactorFit] = {}
    curves: dict[str, tuple[str, np.ndarray]] = {}
    width_rows: list[dict] = []
    for variable in RADIAL_VARIABLES:
        options = RadialOptions(variable=variable)
        table = radial_widths_from_dataset(main, list(check_distances), options)
        by_statistic = {
            stat: va.width_quantities(table, scattering=b, statistic=stat, name=f"{prefix}_{variable}")
            for stat, prefix in QUANTITY_PREFIX.items()
        }
        for i, x in enumerate(check_distances):
            conditioning = str(table["fwhm_conditioning"].values[i])
            for stat, prefix in QUANTITY_PREFIX.items():
                name = va.quantity_name(f"{prefix}_{variable}", b=b, x=float(x))
                estimate = by_statistic[stat][name]
                if stat == "fwhm_smooth":
                    estimate = replace(estimate, note=f"model-free half maximum: {conditioning}")
                measured[name] = estimate
            width_rows.append(
                {
                    "b [1/mm]": b,
                    "x [mm]": float(x),
                    "variable": variable,
                    **{
                        f"{prefix} [mm]": float(table[stat].values[i])
                        for stat, prefix in QUANTITY_PREFIX.items()
                    },
                    "FWHM 95 %": f"[{float(table['fwhm_smooth_low'].values[i]):.4g}, "
                    f"{float(table['fwhm_smooth_high'].values[i]):.4g}]",
                    "model-free half maximum": conditioning,
                }
            )
        curve = radial_fwhm_curve(main, fwhm_distances, options)
        fit = radial_shift_factor(curve, medium)
        fits[variable] = fit
        for name, estimate in fit.quantities().items():
            measured[name.replace("[", f"_{variable}[", 1)] = estimate
        curves[f"fwhm_{variable}"] = ("x", curve.value)
        curves[f"fwhm_{variable}_low"] = ("x", curve.low)
        curves[f"fwhm_{variable}_high"] = ("x", curve.high)
        if variable == "radial_slice":
            slice_curve = curve
    first_rows = []
    every_order = radial_fwhm_curve(main, fwhm_distances, RadialOptions(orders="all"), replicates=False)
    all_fit = radial_shift_factor(every_order, medium, weights_from=slice_curve)
    naive = {orders: _naive_fwhm(main, check_distances, orders) for orders in ("all", "scattered")}
    smooth_all = radial_fwhm_curve(main, check_distances, RadialOptions(orders="all"), replicates=False)
    for i, x in enumerate(check_distances):
        first_rows.append(
            {
                "b [1/mm]": b,
                "x [mm]": float(x),
                "naive FWHM, every order [mm]": naive["all"][i],
                "naive FWHM, first collisions out [mm]": naive["scattered"][i],
                "core FWHM, every order [mm]": float(smooth_all.value[i]),
                "core FWHM, first collisions out [mm]": measured[
                    va.quantity_name("fwhm_core_radial_slice", b=b, x=float(x))
                ].value,
                "s0 every order / out": f"{all_fit.s0.value:.4g} / {fits['radial_slice'].s0.value:.4g}",
                "k every order / out": f"{all_fit.k.value:.4g} / {fits['radial_slice'].k.value:.4g}",
            }
        )
    dataset = xr.Dataset(curves, coords={"x": np.asarray(fwhm_distances, dtype=float)})
    return RadialResult(measured, fits, dataset, first_rows, width_rows)


CONVERGENCE_STATISTICS = ("fwhm_smooth", "rms_radius", "r50", "r90")


def radial_convergence(
    main: xr.Dataset, distances: Sequence[float], group_sizes: Sequence[int] = (1, 2, 4, 8, 16, 32)
) -> xr.Dataset:
    """Relative standard error of each ``radial_slice`` width (first collisions out) vs photons, per distance,
    from groups of m batches (``group_sizes``): ``convergence_rel_error``, ``convergence_seconds``."""
    n = main.sizes["batch"]
    edges = radial_edges(main)
    profiles = radial_profiles_from_dataset(main, distances, RadialOptions())
    sizes = [int(m) for m in group_sizes if n // m >= 2]
    errors = np.full((len(CONVERGENCE_STATISTICS), len(distances), len(sizes)), np.nan)
    for k, m in enumerate(sizes):
        groups = n // m
        means = profiles[: groups * m].reshape(groups, m, *profiles.shape[1:]).mean(axis=1)
        for s, stat in enumerate(CONVERGENCE_STATISTICS):
            function = RADIAL_STATISTICS[stat]
            for j in range(len(distances)):
                values = np.array([function(edges, g[j]).value for g in means])
                finite = values[np.isfinite(values)]
                if finite.size >= 2:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", RuntimeWarning)
                        errors[s, j, k] = np.std(finite, ddof=1) / abs(np.mean(finite))
    photons = np.array(sizes, dtype=float) * main.attrs["photons"] / n
    seconds = np.array(sizes, dtype=float) * main.attrs["seconds"] / n
    return xr.Dataset(
        {
            "convergence_rel_error": (("statistic", "distance", "photons"), errors),
            "convergence_seconds": ("photons", seconds),
        },
        coords={
            "statistic": [QUANTITY_PREFIX[stat] for stat in CONVERGENCE_STATISTICS],
            "distance": list(distances),
            "photons": photons,
        },
    )
