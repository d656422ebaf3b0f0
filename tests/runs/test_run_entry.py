"""A run stored whole: after its batches are stacked once, the run is one store file, read back equal.

The batches are fakes (no Monte Carlo), counted as they are simulated."""

from pathlib import Path

import numpy as np
import xarray as xr

import mspsf.mc
from mspsf.mc.tallies import TallyGrid
from mspsf.runs.mc_batches import RunSpec, run_batches
from mspsf.scene import Medium, Tank
from mspsf.store import Store

SPEC = RunSpec(Tank(Medium(0.0003, 0.1)), 40, 4, 3, ("slice",), None, TallyGrid())


def _fake_simulate(calls: list[int]):
    def simulate(tank, photons, seed, **options):
        calls.append(seed)
        data = xr.Dataset({"v": ("x", np.arange(3.0) + seed)}, attrs={"seconds": 0.5})
        return type("Result", (), {"to_dataset": staticmethod(lambda: data)})()

    return simulate


def test_a_run_read_again_is_one_file_equal_to_its_stacked_batches(tmp_path: Path, monkeypatch) -> None:
    calls: list[int] = []
    monkeypatch.setattr(mspsf.mc, "simulate", _fake_simulate(calls))
    store = Store(tmp_path)
    first = run_batches(SPEC, store)
    assert len(calls) == SPEC.batches and store.has("mc_run", SPEC.run_key())
    for index in range(SPEC.batches):  # the batches are kept as well
        store.discard("mc", SPEC.batch_key(index))
    loaded: list[bool] = []
    again = run_batches(SPEC, store, on_batch=lambda ds, cached: loaded.append(cached))
    assert len(calls) == SPEC.batches  # nothing simulated: the batch files are gone, the run file serves
    assert loaded == [True] * SPEC.batches
    xr.testing.assert_identical(first, again)
    assert again.attrs["photons"] == 40 and list(again["v"].values[:, 0]) == [
        SPEC.batch_seed(i) for i in range(4)
    ]


def test_a_corrupted_run_file_is_stacked_again_from_its_batches(tmp_path: Path, monkeypatch) -> None:
    calls: list[int] = []
    monkeypatch.setattr(mspsf.mc, "simulate", _fake_simulate(calls))
    store = Store(tmp_path)
    first = run_batches(SPEC, store)
    store.path("mc_run", SPEC.run_key()).write_bytes(b"not netcdf")
    again = run_batches(SPEC, store)
    assert len(calls) == SPEC.batches  # restacked from the stored batches, none simulated again
    xr.testing.assert_identical(first, again)
    assert store.has("mc_run", SPEC.run_key())
