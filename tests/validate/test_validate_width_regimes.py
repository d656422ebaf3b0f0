"""The SAA / diffusion switch (mspsf.validate.width_regimes, mspsf.runs.width_regimes) on made-up widths
whose right answer is known by construction."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from mspsf.runs.width_regimes import main, regime_table
from mspsf.validate.width_regimes import fit_switch_depth, regime_fwhm, resolved


def _widths():
    """The MC equals the SAA below T = 2 and diffusion above; the other theory is 50 % off."""
    depth = np.array([0.3, 0.8, 1.5, 2.5, 4.0, 9.0])
    mc = np.array([3.0, 8.0, 20.0, 60.0, 90.0, 150.0])
    saa = np.where(depth < 2, mc, 1.5 * mc)
    diffusion = np.where(depth >= 2, mc, 0.5 * mc)
    return mc, saa, diffusion, depth


def test_switch_is_found_between_the_regimes():
    fit = fit_switch_depth(*_widths())
    assert (fit.low, fit.high) == (1.5, 2.5)
    assert fit.n_good == 6 and fit.max_error == pytest.approx(0.0)
    mc, saa, diffusion, depth = _widths()
    np.testing.assert_allclose(regime_fwhm(saa, diffusion, depth, fit.switch), mc)
    swapped = fit_switch_depth(mc, diffusion, saa, depth)  # theories the wrong way round
    assert swapped.n_good < 6


def test_resolved_needs_three_bins_and_a_tight_interval():
    assert resolved([2.9, 3.0, 30.0], [2.8, 2.9, 28.0], [3.0, 3.1, 32.0], 1.0).tolist() == [False, True, True]
    assert not resolved([30.0], [26.0], [34.1], 1.0)[0]


def _dataset():
    mc, saa, diffusion, depth = _widths()
    shape = (2, 3, 1)  # b, g, distance
    data = {
        "fwhm_scattered_mc": mc,
        "fwhm_scattered_mc_low": 0.97 * mc,
        "fwhm_scattered_mc_high": 1.03 * mc,
        "fwhm_saa": saa,
        "fwhm_diffusion": diffusion,
        "transport_depth": depth,
        "fwhm_scattered_rel_error": np.zeros(6),
    }
    dims = ("b", "g", "distance")
    return xr.Dataset(
        {k: (dims, v.reshape(shape)) for k, v in data.items()},
        coords={"b": [0.1, 1.0], "g": [0.5, 0.7, 0.9], "distance": [60.0]},
        attrs={"dz_mm": 1.0},
    )


def test_held_out_table_and_cli(tmp_path, capsys):
    ds = _dataset()
    _, lines, summary = regime_table(ds, train_g=[0.5, 0.9])
    assert len(lines) == 2 + 6 and "held out: 2 of 2 within 10%" in summary
    with pytest.raises(ValueError, match="exactly one"):
        regime_table(ds)
    path = tmp_path / "sweep.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    assert main([str(path), "--train-b", "0.1"]) == 0
    assert "switch depth" in capsys.readouterr().out
    assert main([str(tmp_path / "missing.nc")]) == 2
