"""Sweeps on an existing Dask scheduler, a worker dying mid-sweep, and a sweep process killed hard."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest
import xarray as xr

from mspsf.runs.sweep import run_sweep
from mspsf.runs.sweep_spec import parse_sweep
from mspsf.store import Store

SMALL = """
batches = 4
distances = [10.0, 30.0]
[fixed]
length = 40.0
width = 200.0
height = 200.0
photons = 8000
[analysis]
"""
# With an isotropic phase function g does not matter: those points share their tasks.
GRID = SMALL + "[grid]\nb = [0.3, 0.6]\ng = [0.8, 0.9]\nphase = ['hg', 'isotropic']\n"
# Heavier: about 10 s of Monte Carlo on 2 cores, so that a kill lands midway.
HEAVY = (
    (SMALL + "[grid]\nb = [0.3, 0.6]\n")
    .replace("photons = 8000", "photons = 400000")
    .replace("batches = 4", "batches = 8")
)


def _cluster():
    from distributed import LocalCluster

    return LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0", silence_logs=50)


def test_existing_scheduler_runs_the_same_tasks(tmp_path):
    spec = parse_sweep(GRID)
    reference = run_sweep(spec, Store(tmp_path / "a"), progress=False)
    with _cluster() as cluster:
        ds = run_sweep(
            spec, Store(tmp_path / "b"), scheduler=cluster.scheduler_address, progress=False, threads=1
        )
    xr.testing.assert_identical(ds, reference)
    assert (ds["error"].values == "").all()
    isotropic = ds.sel(phase="isotropic")
    xr.testing.assert_identical(isotropic.isel(g=0, drop=True), isotropic.isel(g=1, drop=True))
    assert len(list((tmp_path / "b" / "mc").rglob("*.nc"))) == 6 * 4  # 6 distinct points x 4 batches


@pytest.mark.slow
def test_a_worker_that_dies_has_its_tasks_rerun_elsewhere(tmp_path):
    spec = parse_sweep(HEAVY)
    reference = run_sweep(spec, Store(tmp_path / "reference"), progress=False)
    store = Store(tmp_path / "store")
    with _cluster() as cluster:
        result = {}
        thread = threading.Thread(
            target=lambda: result.update(
                ds=run_sweep(spec, store, scheduler=cluster.scheduler_address, progress=False, threads=1)
            )
        )
        thread.start()
        deadline = time.monotonic() + 60
        while not list((store.root / "mc").rglob("*.nc")) and time.monotonic() < deadline:
            time.sleep(0.05)
        worker = next(iter(cluster.workers.values()))
        os.kill(worker.process.pid, signal.SIGKILL)  # mid-task; its nanny starts a new process
        thread.join(timeout=300)
    assert "ds" in result
    assert (result["ds"]["error"].values == "").all()
    xr.testing.assert_identical(result["ds"], reference)


@pytest.mark.slow
def test_sweep_process_killed_hard_resumes_from_the_store(tmp_path, monkeypatch):
    import mspsf.mc

    sweep = tmp_path / "heavy.toml"
    sweep.write_text(HEAVY)
    code = (
        "import mspsf\nfrom mspsf.runs.sweep import run_sweep, load_sweep\n"
        "from mspsf.store import Store\n"
        f"run_sweep(load_sweep({str(sweep)!r}), Store({str(tmp_path / 'store')!r}), progress=False)\n"
    )
    process = subprocess.Popen([sys.executable, "-c", code])
    mc = tmp_path / "store" / "mc"
    deadline = time.monotonic() + 120
    while len(list(mc.rglob("*.nc"))) < 3 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    finished = len(list(mc.rglob("*.json")))  # a batch counts once its checksum sidecar is written
    assert 0 < finished < 16
    calls = []
    real = mspsf.mc.simulate
    monkeypatch.setattr(mspsf.mc, "simulate", lambda *a, **k: calls.append(1) or real(*a, **k))
    spec = parse_sweep(HEAVY)
    resumed = run_sweep(spec, Store(tmp_path / "store"), progress=False)
    assert len(calls) == 16 - finished
    monkeypatch.undo()
    xr.testing.assert_identical(resumed, run_sweep(spec, Store(tmp_path / "reference"), progress=False))
