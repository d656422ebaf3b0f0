"""The engine cross-check: the custom engine and the Mitsuba 3 light tracer on the same tanks, side by side.

Per b and tally the batches are compared bin by bin (:func:`mspsf.mc.mitsuba_compare.compare_batches`,
99.9 %), and both engines' scattered-fluence FWHM curves are kept for the figure.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr
from scipy import stats

from mspsf import validate as va
from mspsf.mc.mitsuba_compare import compare_batches, compare_totals
from mspsf.runs.mc_batches import RunSpec

ENGINES = ("custom", "mitsuba")
COMPARED_TALLIES = ("fluence_scattered", "slice", "escape")


def crosscheck_specs(config: Any, grid: Any) -> dict[tuple[str, float, str], RunSpec]:
    """One run per (b, engine) with ``config.reference_photons`` photons, seeds independent of the others."""
    return {
        ("reference", b, engine): RunSpec(
            config.tank(b),
            config.reference_photons,
            config.batches,
            config.seed + 3,
            ("slice", "fluence", "escape"),
            config.max_angle,
            grid,
            engine=engine,
        )
        for b in config.scatterings
        for engine in ENGINES
    }


def agreement_row(b: float, tally: str, a: np.ndarray, b_batches: np.ndarray, note: str = "") -> dict:
    """A report row comparing per-batch tallies (K, bins) bin by bin; one that cannot be made disagrees."""
    row: dict[str, Any] = {"b [1/mm]": b, "tally": tally}
    try:
        result = compare_batches(a, b_batches)
    except ValueError as error:  # e.g. no bin with counts in every batch: reported, not a crash
        return {**row, "agree": False, "note": f"{note}: {error}" if note else str(error)}
    return {
        **row,
        "bins": result["bins"],
        "chi2/dof": result["chi2_dof"],
        "max |z|": result["max_abs_z"],
        "bound": result["z_bound"],
        "permutation p": result["p_perm"],
        "agree": result["agree"],
        "note": note,
    }


def totals_agreement_row(
    b: float, tally: str, a: np.ndarray, b_batches: np.ndarray, note: str = "", alpha: float = 1e-3
) -> dict:
    """One row comparing the totals over all bins of ``a`` and ``b_batches`` (K, bins) by Welch's test (for
    skewed estimators), in :func:`agreement_row`'s columns (``chi2/dof`` = z^2, ``permutation p`` NaN) plus
    ``z``, ``ratio``, ``ratio low``, ``ratio high`` (95 %)."""
    row: dict[str, Any] = {"b [1/mm]": b, "tally": tally}
    try:
        result = compare_totals(a, b_batches, alpha=alpha)
    except ValueError as error:
        return {**row, "agree": False, "note": f"{note}: {error}" if note else str(error)}
    summary = (
        f"ratio of the totals {result['ratio']:.3f} [{result['ratio_low']:.3f}, {result['ratio_high']:.3f}] "
        f"(95 %), Welch p = {result['p']:.2g}"
    )
    return {
        **row,
        "bins": result["bins"],
        "chi2/dof": result["z"] ** 2,
        "max |z|": abs(result["z"]),
        "bound": float(stats.norm.isf(alpha / 2)),
        "permutation p": float("nan"),
        "agree": result["agree"],
        "note": f"{note}; {summary}" if note else summary,
        "z": result["z"],
        "ratio": result["ratio"],
        "ratio low": result["ratio_low"],
        "ratio high": result["ratio_high"],
    }


def _features(ds: xr.Dataset, tally: str) -> np.ndarray:
    """Per-batch values of ``tally`` as (batches, bins); the escape tally includes the absorbed part."""
    if tally == "escape":
        return np.column_stack([ds["escaped"].values, ds["absorbed"].values])
    return ds[tally].values.reshape(ds.sizes["batch"], -1)


def compare_engines(
    config: Any, b: float, runs: dict, distances: np.ndarray
) -> tuple[list[dict], xr.Dataset]:
    """Agreement rows of one b, and both engines' FWHM curves (dims engine, b, x; mm)."""
    custom, mitsuba = (runs[("reference", b, engine)] for engine in ENGINES)
    rows = [
        agreement_row(b, tally, _features(custom, tally), _features(mitsuba, tally))
        for tally in COMPARED_TALLIES
    ]
    curves = []
    for engine, ds in zip(ENGINES, (custom, mitsuba), strict=True):
        table = va.widths_from_dataset(ds, distances, variable="fluence_scattered", statistics=("fwhm",))
        curves.append(
            xr.Dataset(
                {
                    "reference_fwhm": ("x", table["fwhm"].values),
                    "reference_fwhm_low": ("x", table["fwhm_low"].values),
                    "reference_fwhm_high": ("x", table["fwhm_high"].values),
                },
                coords={"x": distances},
            ).expand_dims(engine=[engine], b=[b])
        )
    return rows, xr.combine_by_coords(curves)
