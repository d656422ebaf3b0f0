"""How well the paper's form fits the widths behind s0 and k, and how they move with the fit's start.

From the stored analysis dataset alone (no simulation): the default estimator's FWHM curve
(``fwhm_radial_slice`` with its 95 % interval over the seed batches, mm, at the distances ``x``) is fitted
again with the run's own fit, :func:`mspsf.validate.shift_factor.fit_shift_factor` with the errors of
:class:`mspsf.validate.radial_analysis.RadialOptions` (by default each point's error is the relative
model error, 3 % of its FWHM), from 10/b (the run's start: it gives the run's s0 and k) and from 15/b.
Each row reports, for the 10/b fit, the rms of the relative residuals (FWHM - fit) / FWHM, chi^2/dof
against the fit's errors and against the statistical errors of the widths, the largest |residual| in
statistical standard errors, and s0 and k from both starts with their covariance 95 % intervals under
the assumed model error (the jackknife over batches needs the replicates, which the dataset does not
keep). The widths at
neighbouring distances share photons, so the statistical chi^2/dof reads as a scale, not a p-value.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import xarray as xr
from scipy import stats

from mspsf.model import mean_square_angle
from mspsf.scene import HenyeyGreenstein
from mspsf.validate.batched import fit_errors
from mspsf.validate.radial_analysis import RadialOptions
from mspsf.validate.shift_factor import ShiftFactorFit, fit_shift_factor, raw_spread_variance

FIT_STARTS = (10.0, 15.0)
"""Starts of the fit range in mean free paths (10/b is the run's default)."""
VARIABLE = "fwhm_radial_slice"
"""The default estimator's FWHM curve in the analysis dataset."""
TITLE = "How well the paper's form fits the default estimator's widths"
TEXT = (
    "The FWHM curve behind s0 and k (radial tally, first collisions out, core FWHM) fitted again from "
    "the stored curve with the run's fit, from 10/b (the run's s0 and k) and from 15/b. Residuals of the "
    "10/b fit: their rms as a share of the FWHM (the fit assumes a {floor:.0%} model error), chi^2/dof "
    "against that model error and against the widths' statistical errors (neighbouring widths share "
    "photons: a scale, not a p-value), the largest |residual| in statistical standard errors. Intervals: "
    "the fit's covariance under that model error, 95 % (the first table's are the jackknife's)."
)


def _interval(estimate) -> str:
    if not estimate.ok:
        return "no value"
    if not estimate.has_interval:
        return f"{estimate.value:.3g}"
    return f"{estimate.value:.3g} [{estimate.low:.3g}, {estimate.high:.3g}]"


def _row(b: float, fits: dict[float, ShiftFactorFit], stderr: np.ndarray, x: np.ndarray) -> dict:
    """One b's row: the 10/b fit's residuals and s0, k from each start."""
    first = fits[FIT_STARTS[0]]
    if not first.ok:
        return {"b [1/mm]": b, "line": f"no fit: {first.reason}"}
    residual = first.fwhm - first.predict(first.distance)
    z = residual / stderr[np.isin(x, first.distance)]
    row = {
        "b [1/mm]": b,
        "rms residual / FWHM": float(np.sqrt(np.mean((residual / first.fwhm) ** 2))),
        "chi2/dof (model error)": first.reduced_chi2,
        "chi2/dof (statistical)": float(np.sum(z**2) / first.dof) if first.dof > 0 else math.nan,
        "max |residual| / stderr": float(np.max(np.abs(z))),
    }
    for start, fit in fits.items():
        row[f"points from {start:g}/b"] = fit.n_points
        row[f"s0 from {start:g}/b"] = _interval(fit.s0) if fit.ok else f"no fit: {fit.reason}"
        row[f"k from {start:g}/b"] = _interval(fit.k) if fit.ok else f"no fit: {fit.reason}"
    return row


def fit_quality_rows(analysis: xr.Dataset, config: dict) -> list[dict]:
    """One row per b of the analysis dataset (module docstring); ``config`` is the run's configuration as
    stored in ``summary.json`` (``absorption`` 1/mm, ``g``, ``batches``)."""
    options = RadialOptions()
    theta2 = mean_square_angle(HenyeyGreenstein(config["g"]))
    t = stats.t.ppf(0.5 + options.level / 2, config["batches"] - 1)
    x = analysis["x"].values
    rows = []
    for b in analysis["b"].values:
        curve = analysis.sel(b=b)
        fwhm = curve[VARIABLE].values
        stderr = (curve[f"{VARIABLE}_high"].values - curve[f"{VARIABLE}_low"].values) / (2 * t)
        errors = fit_errors(stderr, fwhm, options.relative_error_floor, options.weights)
        w1 = raw_spread_variance(config["absorption"], float(b), theta2)
        fits = {
            start: fit_shift_factor(
                x,
                fwhm,
                errors,
                scattering=float(b),
                w1_squared=w1,
                options=dataclasses.replace(options, min_mfp=start),
            )
            for start in FIT_STARTS
        }
        rows.append(_row(float(b), fits, stderr, x))
    return rows


def fit_quality_section(analysis: xr.Dataset, config: dict) -> dict:
    """The report section of :func:`fit_quality_rows` (title, text, columns, rows)."""
    rows = fit_quality_rows(analysis, config)
    columns = list(dict.fromkeys(key for row in rows for key in row if key != "line"))
    text = TEXT.format(floor=RadialOptions().relative_error_floor)
    return {"title": TITLE, "text": text, "columns": columns, "rows": rows}
