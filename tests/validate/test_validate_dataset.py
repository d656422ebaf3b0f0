"""The xarray wrappers on a dataset shaped like the Monte Carlo engine's, with known parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from validate_synthetic import GAUSS_FWHM, beam_dataset, w1_squared_raw

from mspsf.validate import (
    SlabOptions,
    attenuation_from_dataset,
    collect_quantities,
    default_distances,
    medium_from_dataset,
    profiles_from_dataset,
    shift_factor_from_dataset,
    width_quantities,
    widths_from_dataset,
)

A, B, THETA2 = 0.0003, 0.4611, 0.2433


@pytest.fixture(scope="module")
def ds() -> xr.Dataset:
    return beam_dataset(n_batches=8, seed=2)


def expected_sigma(x: float, s0: float = 8.0, k: float = 2 / 3) -> float:
    return math.sqrt(k * w1_squared_raw(x - s0 / B, A, B, THETA2))


def test_medium_and_profiles(ds: xr.Dataset) -> None:
    medium = medium_from_dataset(ds)
    assert (medium.absorption, medium.scattering) == (A, B)
    prof = profiles_from_dataset(ds, [30.5, 99.0])
    assert prof.dims == ("batch", "distance", "z") and prof.sizes["batch"] == 8
    assert prof["reason"].values[0] == "" and "outside" in prof["reason"].values[1]
    assert np.all(np.isnan(prof.values[:, 1]))


def test_width_table(ds: xr.Dataset) -> None:
    distances = [30.5, 45.5, 99.0]
    table = widths_from_dataset(ds, distances, options=SlabOptions(window=1.0))
    assert table.sizes["distance"] == 3 and table.attrs["n_batches"] == 8
    assert table.attrs["variable"] == "slice" and "tank" in table.attrs
    for i, x in enumerate(distances[:2]):
        sigma = expected_sigma(x)
        # 2e5 photons per batch and column, 8 batches: the widths are good to ~1 %
        assert table.fwhm.values[i] == pytest.approx(GAUSS_FWHM * sigma, rel=0.02)
        assert table.gaussian_sigma.values[i] == pytest.approx(sigma, rel=0.02)
        assert table.missed_fraction.values[i] == pytest.approx(0.0, abs=0.02)
        assert table.fwhm_low.values[i] < table.fwhm.values[i] < table.fwhm_high.values[i]
        assert table.fwhm_reason.values[i] == ""
    # the distance outside the tally: NaN everywhere with the profile's reason
    assert math.isnan(table.fwhm.values[2]) and "outside" in table.fwhm_reason.values[2]
    assert "outside" in table.gaussian_sigma_reason.values[2]
    q = width_quantities(table, scattering=B)
    assert list(q) == ["fwhm[b=0.4611,x=30.5]", "fwhm[b=0.4611,x=45.5]", "fwhm[b=0.4611,x=99]"]
    assert q["fwhm[b=0.4611,x=30.5]"].has_interval and not q["fwhm[b=0.4611,x=99]"].ok
    assert "outside" in q["fwhm[b=0.4611,x=99]"].reason


def test_scattered_only_fluence_avoids_the_jump_of_the_total() -> None:
    # An uncollided pencil beam in the central z bin, decaying as exp(-c x), scaled to equal the
    # scattered peak 1 / (sigma sqrt(2 pi)) at x = 30 mm. Where the core dominates (x = 24.5: about 5
    # times the halo peak) the total-fluence FWHM collapses to about a bin; well after (x = 38.5, core
    # ~4 % of the halo peak) it is back near the halo's. The scattered-only FWHM follows
    # 2.35482 sigma(x) at both.
    ds = beam_dataset(n_batches=2, seed=4, x_max=40.0, z_half=40.0, photons_per_column=2e6)
    x = ds["x"].values
    c = A + B
    z_mid = ds.sizes["z"] // 2
    scale = np.exp(c * 30.0) / (expected_sigma(30.0) * math.sqrt(2 * math.pi))
    unc = np.zeros_like(ds["fluence_uncollided"].values)
    unc[:, z_mid, :] = scale * np.exp(-c * x)
    ds["fluence_uncollided"] = (("batch", "z", "x"), unc)
    kw = {"statistics": ("fwhm",), "options": SlabOptions(window=1.0)}
    total = widths_from_dataset(ds, [24.5, 38.5], variable="fluence_total", **kw).fwhm.values
    scat = widths_from_dataset(ds, [24.5, 38.5], variable="fluence_scattered", **kw).fwhm.values
    expected = GAUSS_FWHM * np.array([expected_sigma(24.5), expected_sigma(38.5)])
    np.testing.assert_allclose(scat, expected, rtol=0.03)
    assert total[0] < 0.2  # a couple of 0.1 mm bins, not the 3 mm halo
    assert total[1] == pytest.approx(expected[1], rel=0.06)


def test_shift_factor_from_dataset(ds: xr.Dataset) -> None:
    fit = shift_factor_from_dataset(
        ds, w1_squared=lambda s: w1_squared_raw(s, A, B, THETA2), options=SlabOptions(window=1.0)
    )
    assert fit.ok, fit.reason
    assert fit.scattering == B
    assert fit.s0.value == pytest.approx(8.0, abs=0.05) and fit.k.value == pytest.approx(2 / 3, rel=0.015)
    assert fit.s0_interval.has_interval and fit.k_interval.has_interval


def test_attenuation_from_dataset(ds: xr.Dataset) -> None:
    fit = attenuation_from_dataset(ds)
    assert fit.ok and fit.extinction == pytest.approx(A + B)
    assert fit.c_eff_interval.low < 0.2 < fit.c_eff_interval.high
    measured = collect_quantities(fit)
    assert set(measured) == {"c_eff[b=0.4611]", "c_eff_over_c[b=0.4611]"}


def test_dataset_without_batch_dimension() -> None:
    ds = beam_dataset(n_batches=1, batch_dim=False, x_max=40.0)
    table = widths_from_dataset(ds, [30.5], statistics=("fwhm", "rms_width"))
    assert table.attrs["n_batches"] == 1 and math.isfinite(table.fwhm.item())
    assert math.isnan(table.fwhm_low.item()) and "1 batch: no interval" in table.fwhm_reason.item()
    fit = attenuation_from_dataset(ds)
    assert fit.ok and "1 batch: no interval" in fit.c_eff_interval.reason


def test_default_distances_do_not_overlap() -> None:
    x = np.arange(0.5, 30.0, 1.0)
    d = default_distances(x)
    np.testing.assert_allclose(np.diff(d), 3.0)
    assert d[0] == 1.5 and d[-1] <= x[-2]
    np.testing.assert_allclose(default_distances(x, window=5.0)[:2], [2.5, 7.5])


def test_bad_variables_and_dims_raise(ds: xr.Dataset) -> None:
    with pytest.raises(ValueError, match="variable"):
        profiles_from_dataset(ds, [10.0], variable="nope")
    with pytest.raises(ValueError, match="axis"):
        profiles_from_dataset(ds, [10.0], variable="axis")  # (batch, x): no z
    with pytest.raises(ValueError, match="slice"):
        attenuation_from_dataset(ds, variable="slice")
    with pytest.raises(ValueError, match="tank"):
        medium_from_dataset(xr.Dataset())


def test_shift_factor_with_the_model_package(ds: xr.Dataset) -> None:
    # Without w1_squared the raw eq. 1 comes from mspsf.model with <theta^2> of HG g = 0.9 (0.2433),
    # the value the synthetic data used.
    model = pytest.importorskip("mspsf.model")
    if not hasattr(model, "spread_variance_coefficients"):
        pytest.skip("mspsf.model is not written yet")
    fit = shift_factor_from_dataset(ds, options=SlabOptions(window=1.0))
    assert fit.s0.value == pytest.approx(8.0, abs=0.05) and fit.k.value == pytest.approx(2 / 3, rel=0.015)


def test_derived_axis_scattered() -> None:
    ds = beam_dataset(n_batches=4, x_max=40.0)
    ds["axis_uncollided"] = ds["axis"] * 0.5
    fit = attenuation_from_dataset(ds, variable="axis_scattered")
    assert fit.c_eff.value == pytest.approx(0.2, rel=0.05)
    with pytest.raises(ValueError, match="axis_uncollided"):
        attenuation_from_dataset(beam_dataset(n_batches=2, x_max=20.0), variable="axis_scattered")


def test_width_table_survives_netcdf(tmp_path) -> None:
    pytest.importorskip("h5netcdf")
    table = widths_from_dataset(beam_dataset(n_batches=2, x_max=40.0), [30.5, 99.0])
    path = tmp_path / "widths.nc"
    table.to_netcdf(path, engine="h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        np.testing.assert_allclose(back.fwhm.values, table.fwhm.values)
        assert "outside" in str(back.fwhm_reason.values[1]) and back.attrs["n_batches"] == 2


def test_model_error_floor_keeps_recovery_and_widens_intervals():
    """A 5 % model-error floor on synthetic data of known s0 = 8, k = 2/3 still recovers them (to 1 %,
    the binning bias of the example's widths) and can only widen the covariance interval."""
    from mspsf.validate import shift_factor_from_dataset
    from mspsf.validate.examples import example_dataset

    ds = example_dataset()
    plain = shift_factor_from_dataset(ds, options=SlabOptions(window=1.0))
    floored = shift_factor_from_dataset(ds, options=SlabOptions(window=1.0, relative_error_floor=0.05))
    for fit in (plain, floored):
        assert fit.s0.value == pytest.approx(8.0, rel=0.01)
        assert fit.k.value == pytest.approx(2 / 3, rel=0.01)
    assert floored.k.half_width >= plain.k.half_width
    with pytest.raises(ValueError, match="relative_error_floor"):
        shift_factor_from_dataset(ds, options=SlabOptions(window=1.0, relative_error_floor=-0.1))
