"""The radial widths converge like 1/sqrt(N): slope of log(relative standard error) vs log(photons).

For b = 0.1, 0.2 and 0.4611 /mm (a = 0.0003 /mm, HG g = 0.9, the validation tank), 256 independent
batches of 25 000 photons (seeds 5000 + i) are grouped into runs of m = 1, 2, 4, 8 batches (an 8x range
of photons, 256 down to 32 runs); the spread of each width over the runs is its standard error there.
A least-squares slope of log(error) against log(photons), per distance (60, 120, 180 mm) and per
width, must lie within +-0.15 of -0.5 wherever the width is resolved: finite in every group, and a
relative standard error below 10 % already at the smallest size (25 000 photons). Below that a
statistic is not yet in its 1/sqrt(N) regime: the smooth-core FWHM, a fit whose window moves with the
noise, had 15-30 % errors at 1e5 photons and slopes -0.39 to -0.95 between 1e5 and 8e5 photons at
b = 0.2 (measured while writing this test), so it is left out at these counts. With 32
runs at the largest size each error is known to about 13 %, so the slope to about +-0.06 (1 sigma):
the band is 2.5 sigma. A run whose batches are not independent (every batch the same seed) has no
spread at all, and one whose errors do not fall (the same photons counted m times) gives slope 0,
far outside; the test checks the latter on the same data.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.runs.radial_validation import radial_convergence
from mspsf.scene import HenyeyGreenstein, Medium, Tank

pytestmark = pytest.mark.slow

BATCHES, PHOTONS = 256, 25_000
SIZES = (1, 2, 4, 8)
DISTANCES = [60.0, 120.0, 180.0]
RESOLVED = 0.10
"""Largest relative standard error at the smallest size for which a width's slope is checked."""


def _run(b: float) -> xr.Dataset:
    tank = Tank(Medium(0.0003, b, HenyeyGreenstein(0.9)))
    grid = TallyGrid(dx=4.0, dz=1.0, dy=4.0, dr=1.0)
    batches = [
        simulate(tank, PHOTONS, seed=5000 + i, tallies=["radial"], grid=grid, progress=False).to_dataset()
        for i in range(BATCHES)
    ]
    ds = xr.concat(batches, dim="batch", combine_attrs="override", coords="minimal", compat="override")
    ds.attrs.update(photons=BATCHES * PHOTONS, seconds=float(sum(d.attrs["seconds"] for d in batches)))
    return ds


def _slopes(errors: xr.DataArray) -> dict[tuple[str, float], float]:
    log_n = np.log(errors["photons"].values)
    out = {}
    for stat in errors["statistic"].values:
        for d in DISTANCES:
            e = errors.sel(statistic=stat, distance=d).values
            if np.all(np.isfinite(e)) and np.all(e > 0) and e[0] < RESOLVED:
                out[(str(stat), d)] = float(np.polyfit(log_n, np.log(e), 1)[0])
    return out


@pytest.mark.parametrize("b", [0.1, 0.2, 0.4611])
def test_relative_error_falls_as_one_over_sqrt_photons(b):
    ds = _run(b)
    errors = radial_convergence(ds, DISTANCES, group_sizes=SIZES)["convergence_rel_error"]
    slopes = _slopes(errors)
    assert len(slopes) >= 4, slopes  # most radii are resolved at 25 000 photons
    off = {key: s for key, s in slopes.items() if abs(s + 0.5) > 0.15}
    assert not off, (slopes, errors.values)
    # The same data with each group's photons counted m times (no new information): slope ~ 0.
    repeated = ds.isel(batch=np.repeat(np.arange(BATCHES // 8), 8))
    flat = _slopes(radial_convergence(repeated, DISTANCES, group_sizes=SIZES)["convergence_rel_error"])
    assert all(abs(s + 0.5) > 0.15 for s in flat.values()), flat
