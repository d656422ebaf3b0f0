"""The transport sweep (mspsf.runs.transport_sweep): its columns are the functions they name, the
transport FWHM meets diffusion deep in and the SAA near the entry (independent limits), and a wrong
medium does not."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
import xarray as xr

from mspsf import model
from mspsf.model.diffusion import diffusion_fwhm
from mspsf.model.transport import TransportDiscretisation
from mspsf.reports.sweep_figures import figure_transport_maps
from mspsf.runs.sweep_spec import load_sweep
from mspsf.runs.transport_sweep import THEORIES, holding_table, transport_point, transport_sweep
from mspsf.scene import HenyeyGreenstein, Medium
from mspsf.validate.profiles import PlaneBins
from mspsf.validate.small_angle import saa_table

COARSE = TransportDiscretisation(nodes=2, modes=12, k_per_decade=4)
"""Cheap solver (2 nodes per panel, 12 modes, 4 frequencies per decade) for the bookkeeping and the
deep, diffuse medium; not accurate for forward media (-6.6 % at b = 0.2 /mm, g = 0.95, 60 mm)."""
SWEEP = """
name = "transport-test"
seed = 1
batches = 4
max_angle = 5.0
distances = [60.0, 120.0]
[fixed]
a = 0.0003
phase = "hg"
length = 184.0
width = 1000.0
height = 300.0
photons = 4e6
[grid]
b = [0.2]
g = [0.9]
[tally]
dx = 4.0
dz = 1.0
dy = 4.0
"""


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "sweep.toml"
    path.write_text(SWEEP)
    return load_sweep(path)


def test_transport_meets_diffusion_deep_in_and_the_saa_near_the_entry(spec):
    """b = 1 /mm, g = 0.5 (T = 30 and 60 transport mfp): diffusion within 2 % of the transport FWHM
    (measured -1.1 and +0.2 %, cheap solver); b = 0.2 /mm, g = 0.95 at 60 mm (T = 0.6): the SAA within
    2 % of the default solver (18.03 against 18.25 mm, -1.2 %; the cheap solver's 17.04 mm is 6.6 %
    below the default's at this forward medium, so not used here). The solution for g = 0.9 instead of
    0.95 is 2.2x the SAA's: a wrong medium fails."""
    deep = transport_point(spec, 1.0, 0.5, discretisation=COARSE)
    np.testing.assert_allclose(deep["fwhm_diffusion"], deep["fwhm_scattered_transport"], rtol=0.02)
    near = transport_point(spec, 0.2, 0.95).isel(distance=0)
    assert float(near["fwhm_saa"]) == pytest.approx(float(near["fwhm_scattered_transport"]), rel=0.02)
    wrong = transport_point(spec, 0.2, 0.9, discretisation=COARSE).isel(distance=0)
    assert float(near["fwhm_saa"]) != pytest.approx(float(wrong["fwhm_scattered_transport"]), rel=0.02)


def test_sweep_columns_errors_blend_and_figure(spec):
    ds = transport_sweep(
        spec, np.array([0.2, 1.0]), np.array([0.5, 0.9]), train_g=(0.5,), discretisation=COARSE
    )
    point = ds.sel(b=1.0, g=0.9)
    medium = Medium(0.0003, 1.0, HenyeyGreenstein(0.9))
    distances = [60.0, 120.0]
    np.testing.assert_allclose(point["fwhm_model"], model.spread_fwhm(distances, medium))
    np.testing.assert_allclose(point["fwhm_diffusion"], diffusion_fwhm(medium, distances, 184.0))
    bins = PlaneBins(np.arange(2.0, 184.0, 4.0), np.arange(-149.0, 150.0), dy=4.0, axis_radius=1.0)
    saa = saa_table(medium, bins, distances, fit_range=None)
    np.testing.assert_allclose(point["fwhm_saa"], saa["fwhm"].values)
    transport = point["fwhm_scattered_transport"].values
    np.testing.assert_allclose(point["saa_error"], (transport - saa["fwhm"].values) / transport)
    below = ds["transport_depth"] < ds.attrs["switch_depth"]
    np.testing.assert_array_equal(ds["fwhm_blend"], np.where(below, ds["fwhm_saa"], ds["fwhm_diffusion"]))
    assert ds["held_out"].values.tolist() == [False, True]
    assert {ds[n].attrs["theory"] for n in ds.data_vars if "theory" in ds[n].attrs} == set(THEORIES)
    assert len(holding_table(ds)) == 2 + len(THEORIES) * 2
    fig = figure_transport_maps(ds)
    assert len(fig.axes) == len(THEORIES) * 2 + 1  # the maps and the colour bar
    plt.close(fig)


def test_cli_writes_the_dataset_the_maps_and_the_table(spec, tmp_path, capsys, monkeypatch):
    import mspsf.runs.transport_sweep as module

    sweep_file = tmp_path / "sweep.toml"
    sweep_file.write_text(SWEEP)
    monkeypatch.setattr(module, "TransportDiscretisation", lambda **kw: COARSE)
    out = tmp_path / "out"
    args = [
        str(sweep_file),
        "--b",
        "0.2",
        "1.0",
        "2",
        "--g",
        "0.5",
        "0.9",
        "2",
        "--store",
        str(tmp_path / "s"),
    ]
    assert module.main([*args, "--out", str(out)]) == 0
    ds = xr.open_dataset(out / "transport_sweep.nc", engine="h5netcdf")
    assert dict(ds.sizes) == {"b": 2, "g": 2, "distance": 2}
    assert (out / "sweep_transport_theories.png").stat().st_size > 1000
    printed = capsys.readouterr().out
    assert "| blend | 60 |" in printed and "switch depth T*" in printed
