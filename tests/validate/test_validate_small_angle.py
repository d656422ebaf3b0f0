"""The SAA read like the Monte Carlo (mspsf.validate.small_angle) and the radial second moment
(mspsf.validate.radial_moments).

Independent sources: a round Gaussian has <rho^2> = 2 sigma^2; a medium without scattering has
c_eff = c exactly; and, in the slow tier, the custom Monte Carlo engine in a thin forward-scattering
medium (b = 0.05 /mm, g = 0.9), where the small-angle approximation is known to hold.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from mspsf.scene import HenyeyGreenstein, Medium, Tank
from mspsf.validate import SlabOptions
from mspsf.validate.profiles import PlaneBins
from mspsf.validate.radial_moments import radial_second_moment, second_moment_table
from mspsf.validate.small_angle import relative_error, saa_attenuation, saa_table, saa_table_for_dataset

Z = np.arange(-499.0, 500.0)  # the validation tank's laser-plane bins (1 mm, one centred on the axis)
X = (np.arange(46) + 0.5) * 4.0  # 184 mm in 4 mm bins


def test_round_gaussian_second_moment_and_window():
    sigma = 12.0
    profile = np.exp(-(Z**2) / (2 * sigma**2))
    assert radial_second_moment(Z, profile).value == pytest.approx(math.sqrt(2) * sigma, rel=1e-3)
    # within a (in sigma): int_0^a s^3 e^{-s^2/2} ds / int_0^a s e^{-s^2/2} ds, t = a^2 / 2
    cut = 2 * sigma + 0.5  # a bin edge
    t = (cut / sigma) ** 2 / 2
    inside = 2 * (1 - (1 + t) * math.exp(-t)) / (1 - math.exp(-t))
    got = radial_second_moment(Z, profile, window=cut).value
    assert got == pytest.approx(sigma * math.sqrt(inside), rel=2e-3)
    assert got != pytest.approx(radial_second_moment(Z, profile, window=cut + 1).value, rel=2e-3)
    assert radial_second_moment(Z, np.full_like(Z, np.nan)).reason == "profile holds non-finite values"


def test_second_moment_table_bootstraps_batches():
    rng = np.random.default_rng(5)
    sigma = 10.0
    base = np.exp(-(Z[:, None] ** 2) / (2 * sigma**2)) * np.ones((1, X.size))
    batches = base[None] * rng.normal(1.0, 0.05, size=(8, Z.size, X.size))
    ds = xr.Dataset(
        {"fluence_scattered": (("batch", "z", "x"), batches)}, coords={"z": Z, "x": X}, attrs={"tank": "{}"}
    )
    t = second_moment_table(ds, [60.0, 120.0])
    assert np.all(t.r2_low.values < math.sqrt(2) * sigma) and np.all(math.sqrt(2) * sigma < t.r2_high.values)
    assert np.all(t.r2_high.values - t.r2_low.values < 0.1 * sigma)


def test_no_scattering_attenuates_at_c():
    medium = Medium(0.02, 1e-9, HenyeyGreenstein(0.9))
    fit = saa_attenuation(medium, X, axis_radius=1.0, fit_range=(10.0, 170.0))
    assert fit.ratio.value == pytest.approx(1.0, abs=1e-6)


def test_wider_phase_function_gives_wider_binned_profiles():
    """At 120 mm in b = 0.05 /mm the scattered core widens from g = 0.9 to 0.8 (a lower g spreads more)."""
    bins = PlaneBins(X, Z, dy=4.0, axis_radius=1.0)
    narrow = saa_table(Medium(0.0003, 0.05, HenyeyGreenstein(0.9)), bins, [120.0], fit_range=None)
    wide = saa_table(Medium(0.0003, 0.05, HenyeyGreenstein(0.8)), bins, [120.0], fit_range=None)
    assert wide.r2_cone.item() > narrow.r2_cone.item()
    assert wide.r90.item() > narrow.r90.item()
    assert math.isnan(narrow.c_eff_over_c.item())


def test_relative_error_sign_and_nan():
    np.testing.assert_allclose(relative_error([10.0, np.nan, 0.0], [9.0, 1.0, 1.0]), [0.1, np.nan, np.nan])


@pytest.mark.slow
def test_saa_matches_monte_carlo_in_a_thin_forward_medium():
    """b = 0.05 /mm, g = 0.9, a = 0.0003 /mm, 4e6 photons in 4 seed batches (seeds 11-14), sweep bins.

    Bound (stated before looking at any other medium): the SAA's scattered-fluence FWHM within 10 %
    of the Monte Carlo's at 60, 90 and 120 mm, and its c_eff / c within 0.03 of the Monte Carlo's
    (the MC's bootstrap standard error is about 0.01). Measured: the SAA 1-4 % narrower, c_eff / c
    0.911 against 0.910. The same bound fails for the SAA evaluated with g = 0.8 (FWHM -13 % at 90 mm
    and -26 % at 120 mm; c_eff / c 0.962) and with b = 0.06 /mm (c_eff / c 0.83)."""
    from mspsf.mc import TallyGrid, simulate
    from mspsf.validate.dataset import attenuation_from_dataset, widths_from_dataset

    medium = Medium(0.0003, 0.05, HenyeyGreenstein(0.9))
    tank = Tank(medium=medium, length=184.0, width=1000.0, height=1000.0)
    grid = TallyGrid(dx=4.0, dz=1.0, dy=4.0)
    runs = [
        simulate(
            tank, 1_000_000, seed=11 + i, tallies=("fluence", "axis"), grid=grid, progress=False
        ).to_dataset()
        for i in range(4)
    ]
    ds = xr.concat(runs, dim="batch", compat="override", combine_attrs="override", coords="minimal")
    distances = [60.0, 90.0, 120.0]
    mc = widths_from_dataset(ds, distances, variable="fluence_scattered", statistics=("fwhm",))
    c = medium.extinction
    fit_range = (3.0 / c, min(23.0 / c, 174.0))
    mc_ratio = attenuation_from_dataset(
        ds, fit_range=fit_range, options=SlabOptions(attenuation_weighted=False)
    ).ratio.value

    def within(saa):
        fwhm_ok = np.all(np.abs(relative_error(mc.fwhm.values, saa.fwhm.values)) <= 0.10)
        return bool(fwhm_ok), bool(abs(saa.c_eff_over_c.item() - mc_ratio) <= 0.03)

    assert within(saa_table_for_dataset(ds, distances, fit_range=fit_range)) == (True, True)
    wrong_g = Medium(0.0003, 0.05, HenyeyGreenstein(0.8))
    bins = PlaneBins(ds.x.values, ds.z.values, dy=4.0, axis_radius=1.0)
    assert within(saa_table(wrong_g, bins, distances, fit_range=fit_range)) == (False, False)
    wrong_b = Medium(0.0003, 0.06, HenyeyGreenstein(0.9))
    assert within(saa_table(wrong_b, bins, distances, fit_range=fit_range))[1] is False
