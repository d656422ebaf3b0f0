"""The validation report's theory section (mspsf.runs.validation_theories) on a tiny Monte Carlo run:
each column is the quantity it names, computed by the function that defines it."""

import numpy as np
import pytest
import xarray as xr

from mspsf import model
from mspsf import validate as va
from mspsf.mc import TallyGrid, simulate
from mspsf.model.diffusion import diffusion_fwhm
from mspsf.runs.validation import ValidationConfig
from mspsf.runs.validation_theories import theory_section
from mspsf.validate.small_angle import saa_table_for_dataset


def test_theory_section_columns():
    config = ValidationConfig(scatterings=(0.2,), photons=30_000, batches=3, check_distances=(60.0, 120.0))
    tank = config.tank(0.2)
    grid = TallyGrid(dx=config.dx, dz=config.dz, dy=config.dy)
    batches = [
        simulate(tank, 10_000, seed=i, tallies=("fluence", "axis"), grid=grid, progress=False).to_dataset()
        for i in range(3)
    ]
    ds = xr.concat(batches, dim="batch", compat="override", combine_attrs="override", coords="minimal")
    runs = {("main", 0.2, config.max_angle): ds}
    measured = {va.quantity_name("c_eff_over_c", b=0.2): va.Estimate(0.33)}
    section = theory_section(config, runs, measured)
    rows = section["rows"]
    assert [r["x [mm]"] for r in rows] == [60.0, 120.0]
    medium = config.medium(0.2)
    np.testing.assert_allclose([r["paper model"] for r in rows], model.spread_fwhm([60.0, 120.0], medium))
    c = medium.extinction
    saa = saa_table_for_dataset(ds, [60.0, 120.0], fit_range=(3 / c, 23 / c))
    np.testing.assert_allclose([r["SAA"] for r in rows], saa["fwhm"].values)
    np.testing.assert_allclose([r["diffusion"] for r in rows], diffusion_fwhm(medium, [60.0, 120.0], 184.0))
    assert rows[0]["c_eff/c MC"] == 0.33 and rows[1]["c_eff/c MC"] is None
    assert rows[0]["c_eff/c SAA"] == pytest.approx(float(saa["c_eff_over_c"].item()))
    for r in rows:
        assert r["MC low"] <= r["MC FWHM [mm]"] <= r["MC high"]
