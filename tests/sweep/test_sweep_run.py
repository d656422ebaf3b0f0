"""Running sweeps: results, resuming after a kill, corrupted store files, failing points, Dask.

Tiny tanks (40 x 200 x 200 mm) and a few thousand photons per point: these tests check the
bookkeeping (what is simulated, stored, reloaded and recorded), not the physics.
"""

import argparse
import shutil

import numpy as np
import pytest
import xarray as xr

import mspsf.mc
from mspsf.runs.mc_batches import run_batches
from mspsf.runs.sweep import (
    POINT_KIND,
    SWEEP_KIND,
    add_sweep_arguments,
    analyse_point,
    main_sweep,
    run_sweep,
    sweep_key,
)
from mspsf.runs.sweep_spec import parse_sweep
from mspsf.store import Store

TINY = """
name = "tiny"
batches = 2
distances = [10.0, 20.0, 30.0]
[fixed]
length = 40.0
width = 200.0
height = 200.0
photons = 3000
[grid]
b = [0.3, 0.6]
g = [0.8, 0.9, 1.0]
[analysis]
"""
TASKS = 2 * 2 * 2  # valid points (g = 1.0 is invalid) x batches
REAL_SIMULATE = mspsf.mc.simulate


@pytest.fixture(scope="module")
def spec():
    return parse_sweep(TINY)


@pytest.fixture(scope="module")
def reference(spec, tmp_path_factory):
    """The uninterrupted in-process sweep, in its own store."""
    store = Store(tmp_path_factory.mktemp("reference"))
    return run_sweep(spec, store, progress=False), store


class Counter:
    """Counts ``mspsf.mc.simulate`` calls; raises KeyboardInterrupt (a kill) after ``stop_after``."""

    def __init__(self, monkeypatch, stop_after=None):
        self.calls = 0
        self.stop_after = stop_after
        real = REAL_SIMULATE

        def counting(*args, **kwargs):
            if self.stop_after is not None and self.calls >= self.stop_after:
                raise KeyboardInterrupt("killed by the test")
            self.calls += 1
            return real(*args, **kwargs)

        monkeypatch.setattr(mspsf.mc, "simulate", counting)


def test_dataset_has_the_grid_dimensions_and_the_invalid_points_errors(reference, spec):
    ds, store = reference
    assert dict(ds.sizes) == {"b": 2, "g": 3, "distance": 3}
    for name in ("s0", "s0_low", "s0_high", "k", "c_eff_over_c", "fwhm_rel_error", "fwhm_model", "error"):
        assert name in ds
    assert ds["fwhm_rel_error"].dims == ("b", "g", "distance")
    assert float(ds["length"]) == 40.0  # a fixed parameter is a scalar coordinate
    errors = ds["error"].values
    assert all("g = 1.0 is outside the valid range" in e for e in errors[:, 2])
    assert not any(errors[:, :2].ravel())
    assert np.isnan(ds["fwhm_mc"].values[:, 2]).all() and np.isfinite(ds["fwhm_mc"].values[:, :2]).all()
    assert ds.attrs["failed_points"] == 2 and "[grid]" in ds.attrs["sweep_toml"]
    assert store.has(SWEEP_KIND, sweep_key(spec))


def test_model_error_is_the_relative_difference_to_spread_fwhm(reference):
    ds, _ = reference
    from mspsf import model
    from mspsf.scene import HenyeyGreenstein, Medium

    point = ds.sel(b=0.6, g=0.9)
    expected = model.spread_fwhm(ds["distance"].values, Medium(0.0003, 0.6, HenyeyGreenstein(0.9)))
    np.testing.assert_allclose(point["fwhm_model"].values, expected)
    np.testing.assert_allclose(
        point["fwhm_rel_error"].values, (point["fwhm_mc"] - expected).values / point["fwhm_mc"].values
    )
    assert (point["before_onset"].values == (ds["distance"].values < 8 / 0.6)).all()


def test_point_batches_are_those_of_a_single_run_and_give_its_analysis(reference, spec, monkeypatch):
    """The sweep's tasks are the seed batches of run_batches: same store keys, same stacked result."""
    ds, store = reference
    point = next(p for p in spec.points() if p.params["b"] == 0.6 and p.params["g"] == 0.8)
    run = spec.run_spec(point)
    counter = Counter(monkeypatch)
    stacked = run_batches(run, store)
    assert counter.calls == 0  # every batch of the point is already in the store under run_batches' keys
    direct = analyse_point(run, stacked, {"distances": list(spec.distances), **spec.analysis})
    np.testing.assert_array_equal(direct["fwhm_mc"].values, ds["fwhm_mc"].sel(b=0.6, g=0.8).values)
    np.testing.assert_array_equal(direct["c_eff_over_c"].values, ds["c_eff_over_c"].sel(b=0.6, g=0.8).values)
    assert float(stacked.attrs["photons"]) == 3000


def test_transport_column_is_the_solution_read_on_the_points_bins(reference, spec, monkeypatch):
    """With ``analysis.transport`` the point gains the transport FWHMs (here with a cheap solver) and
    the MC's errors against them; without it they are NaN (the reference sweep)."""
    import functools

    import mspsf.runs.sweep as sweep
    from mspsf.model.transport import TransportDiscretisation
    from mspsf.runs.transport_theory import plane_tallies_for_dataset, transport_fwhm_for_dataset

    ds, store = reference
    assert np.isnan(ds["fwhm_scattered_transport"].values).all()
    coarse = TransportDiscretisation(nodes=2, modes=8, k_per_decade=4)
    monkeypatch.setattr(
        sweep,
        "plane_tallies_for_dataset",
        functools.partial(plane_tallies_for_dataset, discretisation=coarse),
    )
    point = next(p for p in spec.points() if p.params["b"] == 0.6 and p.params["g"] == 0.8)
    run = spec.run_spec(point)
    stacked = run_batches(run, store)
    result = analyse_point(
        run, stacked, {"distances": list(spec.distances), **spec.analysis, "transport": True}
    )
    for variable, name, mc in (
        ("fluence_scattered", "fwhm_scattered_transport", "fwhm_scattered_mc"),
        ("slice", "fwhm_transport", "fwhm_mc"),
    ):
        expected = transport_fwhm_for_dataset(stacked, spec.distances, variable, discretisation=coarse)
        np.testing.assert_allclose(result[name].values, expected)
        np.testing.assert_allclose(
            result[f"{name}_rel_error"].values, (result[mc].values - expected) / result[mc].values
        )


def test_killed_sweep_resumes_without_recomputing_finished_tasks(reference, spec, tmp_path, monkeypatch):
    store = Store(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        Counter(monkeypatch, stop_after=3)
        run_sweep(spec, store, progress=False)
    assert len(list((tmp_path / "mc").rglob("*.nc"))) == 3  # each finished batch was saved at once
    counter = Counter(monkeypatch)
    resumed = run_sweep(spec, store, progress=False)
    assert counter.calls == TASKS - 3
    xr.testing.assert_identical(resumed, reference[0])
    again = Counter(monkeypatch)
    xr.testing.assert_identical(run_sweep(spec, store, progress=False), reference[0])
    assert again.calls == 0


def _one_file(store, kind):
    return sorted((store.root / kind).rglob("*.nc"))[0]


def test_corrupted_batch_file_is_detected_and_recomputed(reference, spec, tmp_path, monkeypatch):
    store = Store(tmp_path)
    run_sweep(spec, store, progress=False)
    path = _one_file(store, "mc")
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])  # truncated, as by a crash
    shutil.rmtree(store.root / POINT_KIND)  # so that the analyses read the batches again
    counter = Counter(monkeypatch)
    xr.testing.assert_identical(run_sweep(spec, store, progress=False), reference[0])
    assert counter.calls == 1


def test_corrupted_point_file_is_recomputed_from_the_stored_batches(reference, spec, tmp_path, monkeypatch):
    store = Store(tmp_path)
    run_sweep(spec, store, progress=False)
    path = _one_file(store, POINT_KIND)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF  # one flipped byte: the checksum no longer matches
    path.write_bytes(bytes(data))
    counter = Counter(monkeypatch)
    xr.testing.assert_identical(run_sweep(spec, store, progress=False), reference[0])
    assert counter.calls == 0
    assert store.has(POINT_KIND, path.stem)


def test_a_failing_task_is_recorded_and_the_sweep_goes_on(spec, tmp_path, monkeypatch):
    real = REAL_SIMULATE

    def fragile(tank, *args, **kwargs):
        if tank.medium.scattering == 0.3 and tank.medium.phase.g == 0.8:
            raise RuntimeError("engine failure for this medium")
        return real(tank, *args, **kwargs)

    monkeypatch.setattr(mspsf.mc, "simulate", fragile)
    ds = run_sweep(spec, Store(tmp_path), progress=False)
    assert ds["error"].sel(b=0.3, g=0.8).item() == "RuntimeError: engine failure for this medium"
    assert np.isnan(ds["s0"].sel(b=0.3, g=0.8)) and np.isnan(ds["fwhm_mc"].sel(b=0.3, g=0.8)).all()
    assert ds["error"].sel(b=0.6, g=0.8).item() == ""
    assert np.isfinite(ds["fwhm_mc"].sel(b=0.6, g=0.8)).all()
    assert ds.attrs["failed_points"] == 3


def test_local_dask_cluster_gives_the_in_process_dataset(reference, spec, tmp_path):
    ds = run_sweep(spec, Store(tmp_path), workers=2, progress=False)
    xr.testing.assert_identical(ds, reference[0])
    assert len(list((tmp_path / "mc").rglob("*.nc"))) == TASKS  # the workers wrote every batch


def _cli_args(tmp_path, sweep_text):
    sweep = tmp_path / "tiny.toml"
    sweep.write_text(sweep_text)
    parser = argparse.ArgumentParser()
    add_sweep_arguments(parser)
    return parser.parse_args(
        [str(sweep), "-q", "--store", str(tmp_path / "store"), "--reports", str(tmp_path)]
    )


def test_cli_writes_dataset_and_maps(tmp_path, capsys):
    assert main_sweep(_cli_args(tmp_path, TINY.replace("g = [0.8, 0.9, 1.0]", "g = [0.8, 0.9]"))) == 0
    out = tmp_path / "sweep-tiny"
    for name in ("sweep.nc", "sweep_fits.png", "sweep_fwhm_error.png", "sweep_fwhm_scattered_error.png"):
        assert (out / name).stat().st_size > 1000
    assert "4 of 4 points" in capsys.readouterr().out


def test_cli_refuses_invalid_points_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setattr(mspsf.mc, "simulate", lambda *a, **k: pytest.fail("simulated despite invalid points"))
    with pytest.raises(ValueError, match=r"2 invalid points: b=0.3, g=1, .*outside the valid range"):
        main_sweep(_cli_args(tmp_path, TINY))
    assert not (tmp_path / "sweep-tiny").exists() and not (tmp_path / "store").exists()


def test_workers_and_scheduler_are_exclusive(spec, tmp_path):
    with pytest.raises(ValueError, match="not both"):
        run_sweep(spec, Store(tmp_path), workers=2, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ValueError, match="workers = 0 is not valid"):
        run_sweep(spec, Store(tmp_path), workers=0)


def test_engine_key_runs_the_mitsuba_tracer(tmp_path, monkeypatch):
    engines = []

    def spy(*args, **kwargs):
        engines.append(kwargs.get("engine", "custom"))
        return REAL_SIMULATE(*args, **kwargs)

    monkeypatch.setattr(mspsf.mc, "simulate", spy)
    spec = parse_sweep('engine = "mitsuba"\n' + TINY.replace("g = [0.8, 0.9, 1.0]", "g = [0.9]"))
    ds = run_sweep(spec, Store(tmp_path), progress=False)
    assert engines == ["mitsuba"] * 4  # 2 points x 2 batches, all on the tracer
    assert ds.attrs["mc_engine"] == "mitsuba" and np.isfinite(ds["fwhm_mc"].values).all()
