"""The engine's interface: input validation before any kernel, tallies on request, the dataset."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

import mspsf  # noqa: F401
import mspsf.mc.engine as engine
from mspsf.mc import FACES, TallyGrid, TallyNotComputed, TankResult, simulate
from mspsf.mc.numpy_walk import numpy_walk
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium, Tank

SMALL = dict(length=10.0, width=8.0, height=8.0)


@pytest.fixture
def tank():
    return Tank(Medium(0.01, 0.2, HenyeyGreenstein(0.8)), **SMALL)


@pytest.fixture
def no_kernel(monkeypatch):
    """Fail loudly if a kernel would be built."""

    class Forbidden:
        def __init__(self, *args, **kwargs):
            raise AssertionError("a kernel was built before the arguments were validated")

    monkeypatch.setattr(engine, "_Kernel", Forbidden)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(photons=0), "photons = 0"),
        (dict(photons=-5), "photons = -5"),
        (dict(photons=1.5), "photons = 1.5"),
        (dict(photons=float("nan")), "photons"),
        (dict(photons="100"), "photons"),
        (dict(photons=True), "photons"),
        (dict(seed=-1), "seed = -1"),
        (dict(seed=1.0), "seed = 1.0"),
        (dict(max_angle=0), "max_angle = 0"),
        (dict(max_angle=181), "max_angle = 181"),
        (dict(max_angle=float("nan")), "max_angle"),
        (dict(tallies=["slice", "bogus"]), "valid names: slice, fluence, axis, escape, side_view"),
        (dict(max_events=0), "max_events"),
        (dict(roulette=1.5), "roulette"),
        (dict(batch_size=0), "batch_size"),
        (dict(grid=TallyGrid(dy=100.0)), "dy"),
    ],
)
def test_invalid_arguments_raise_before_any_kernel(tank, no_kernel, kwargs, match):
    args = dict(photons=100, seed=0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        simulate(tank, args.pop("photons"), args.pop("seed"), progress=False, **args)


def test_invalid_scenes_raise_value_error():
    """NaN coefficients, zero-size tanks and negative densities are rejected when the scene is built."""
    with pytest.raises(ValueError, match="absorption"):
        Medium(float("nan"), 0.1)
    with pytest.raises(ValueError, match="scattering"):
        Medium(0.1, float("nan"))
    for name in ("length", "width", "height"):
        with pytest.raises(ValueError, match=name):
            Tank(Medium(0.1, 0.1), **{name: 0.0})
    with pytest.raises(ValueError, match="negative"):
        DensityGrid(-np.ones((2, 2, 2)))
    with pytest.raises(ValueError, match="tank"):
        simulate("not a tank", 10, 0, progress=False)


def test_integral_float_photons_and_only_requested_tallies(tank):
    r = simulate(tank, 1e3, seed=0, tallies=["escape"], progress=False)
    assert r.photons == 1000
    with pytest.raises(TallyNotComputed, match="slice"):
        _ = r.slice
    assert not hasattr(r, "fluence")
    ds = r.to_dataset()
    assert "slice" not in ds and "escaped" in ds and "events" in ds


def test_dataset_round_trip(tmp_path, tank):
    """All tallies through to_netcdf(h5netcdf) / open_dataset / from_dataset, names and units intact."""
    names = ["slice", "fluence", "axis", "escape", "side_view"]
    r = simulate(tank, 5_000, seed=3, tallies=names, max_angle=10.0, progress=False)
    ds = r.to_dataset()
    for coord in ("x", "z", "face", "view_x", "view_z"):
        assert coord in ds.coords
    assert list(ds["face"].values) == list(FACES)
    expected = {
        "slice": ("z", "x"),
        "fluence_uncollided": ("z", "x"),
        "fluence_scattered": ("z", "x"),
        "axis": ("x",),
        "escaped": ("face",),
        "absorbed": (),
        "roulette_balance": (),
        "truncated_photons": (),
        "truncated_weight": (),
        "events": (),
        "side_view": ("view_z", "view_x"),
    }
    for name, dims in expected.items():
        assert ds[name].dims == dims, name
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    for key in (
        "photons",
        "seed",
        "backend",
        "code_version",
        "max_angle_deg",
        "seconds",
        "dx_mm",
        "dy_mm",
        "dz_mm",
    ):
        assert key in ds.attrs, key
    assert json.loads(ds.attrs["tank"]) == tank.to_dict()
    assert ds.attrs["max_angle_deg"] == 10.0 and ds.attrs["backend"] == "llvm"
    assert ds["x"].values[0] == pytest.approx(0.5) and ds["z"].values[ds.sizes["z"] // 2] == pytest.approx(
        0.0
    )
    path = tmp_path / "run.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        r2 = TankResult.from_dataset(back.load())
    assert r2.tank == tank and r2.photons == r.photons and r2.seed == 3 and r2.events == r.events
    assert r2.max_angle == 10.0 and r2.tallies == r.tallies
    for name in ("slice", "axis", "side_view"):
        np.testing.assert_array_equal(getattr(r2, name), getattr(r, name))
    np.testing.assert_array_equal(r2.fluence.scattered, r.fluence.scattered)
    assert r2.escaped == r.escaped and r2.absorbed == r.absorbed
    assert r2.to_dataset().equals(ds)  # data and coordinates (not attributes)


def test_batches_average_to_combined_estimate(tank):
    """Tallies are per launched photon: averaging equal-size runs along a batch dimension is the
    estimate of the pooled run (exactly the mean of the parts)."""
    runs = [simulate(tank, 2_000, seed=s, tallies=["slice", "escape"], progress=False) for s in (1, 2)]
    stacked = xr.concat([r.to_dataset() for r in runs], dim="batch")
    mean = stacked.mean("batch")
    np.testing.assert_allclose(mean["slice"].values, (runs[0].slice + runs[1].slice) / 2)
    assert mean["absorbed"].item() == pytest.approx((runs[0].absorbed + runs[1].absorbed) / 2)


def test_heterogeneous_dataset_keeps_density(tmp_path):
    values = np.random.default_rng(0).random((3, 2, 4))
    tank = Tank(Medium(0.01, 0.1), density=DensityGrid(values), **SMALL)
    r = simulate(tank, 1_000, seed=0, tallies=["escape"], progress=False)
    path = tmp_path / "h.nc"
    r.to_dataset().to_netcdf(path, engine="h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        back = TankResult.from_dataset(ds.load())
    assert back.tank == tank


def test_progress_bar_runs(tank, capsys):
    r = simulate(tank, 3_000, seed=0, tallies=["escape"], progress=True, batch_size=1_000)
    assert r.photons == 3_000
    assert "photon" in capsys.readouterr().err


def test_engine_agrees_with_numpy_walk():
    """The engine and the independent numpy walk (shared code: none) agree on every escape fraction
    within 4.5 sigma (variance <= 2 p (1 - p) / N) and on the slice total within 5 % (2e4 photons
    each, seeds 1 and 2; confidence > 99.9 %)."""
    tank = Tank(Medium(0.02, 0.3, HenyeyGreenstein(0.9)), length=20.0, width=16.0, height=16.0)
    n = 20_000
    r = simulate(tank, n, seed=1, tallies=["slice", "escape"], progress=False)
    q = numpy_walk(tank, n, seed=2)
    for key in FACES:
        p = (r.escaped[key] + q.escaped[key]) / 2
        assert abs(r.escaped[key] - q.escaped[key]) <= 4.5 * math.sqrt(2 * p * (1 - p) / n) + 1e-12, key
    assert r.slice.sum() == pytest.approx(q.slice.sum(), rel=0.05)
    assert r.events_per_photon == pytest.approx(q.events / n, rel=0.05)
