"""How well the paper's form fits the default estimator's widths (mspsf.reports.fit_quality), on made-up
FWHM curves: the paper's form itself (s0 = 8, k = 2/3 from any start, residuals nil) and a curve that
bends away from it (residuals of several percent, k moving with the fit's start)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from mspsf.model import mean_square_angle
from mspsf.reports.fit_quality import fit_quality_rows
from mspsf.scene import HenyeyGreenstein
from mspsf.validate.shift_factor import fwhm_model, raw_spread_variance

CONFIG = {"absorption": 0.0003, "g": 0.9, "batches": 8}
B = np.array([0.05, 0.2, 0.4611])
X = np.arange(6.0, 184.0, 12.0)


def _dataset(bend: float) -> xr.Dataset:
    """FWHM curves of the paper's form (s0 = 8, k = 2/3) times ``1 + bend (x / 184 mm)^2``, each with a
    95 % interval of +-1 % (b = 0.05: no distance past 10/b = 200 mm)."""
    theta2 = mean_square_angle(HenyeyGreenstein(CONFIG["g"]))
    curves = np.array(
        [
            fwhm_model(
                X, 8.0, 2 / 3, scattering=b, w1_squared=raw_spread_variance(CONFIG["absorption"], b, theta2)
            )
            * (1 + bend * (X / 184.0) ** 2)
            for b in B
        ]
    )
    data = {"fwhm_radial_slice": (("b", "x"), curves)}
    data["fwhm_radial_slice_low"] = (("b", "x"), 0.99 * curves)
    data["fwhm_radial_slice_high"] = (("b", "x"), 1.01 * curves)
    return xr.Dataset(data, coords={"b": B, "x": X})


def test_the_papers_form_is_fitted_exactly_from_either_start():
    rows = fit_quality_rows(_dataset(0.0), CONFIG)
    assert rows[0] == {"b [1/mm]": 0.05, "line": rows[0]["line"]}
    assert rows[0]["line"].startswith("no fit: fit range [200, 174] mm is empty")
    for row in rows[1:]:
        assert row["rms residual / FWHM"] < 1e-6
        assert row["max |residual| / stderr"] < 1e-3
        for start in ("10", "15"):
            assert float(row[f"s0 from {start}/b"].split()[0]) == pytest.approx(8.0, rel=1e-3)
            assert float(row[f"k from {start}/b"].split()[0]) == pytest.approx(2 / 3, rel=1e-3)
            assert row[f"points from {start}/b"] >= 3


def test_a_curve_bending_away_from_the_form_shows_in_the_residuals_and_in_k():
    """A 10 % bend at the far end: residuals of about 2 %, several standard errors of the +-1 % widths,
    and k differs between the fits from 10/b and from 15/b."""
    rows = fit_quality_rows(_dataset(0.10), CONFIG)
    for row in rows[1:]:
        assert row["rms residual / FWHM"] > 0.01  # 1.7 and 1.9 %
        assert row["chi2/dof (statistical)"] > 10  # 19 and 25
        k10, k15 = (float(row[f"k from {start}/b"].split()[0]) for start in ("10", "15"))
        assert abs(k15 - k10) > 0.02 * k10  # 0.754 -> 0.802, 0.741 -> 0.764
