"""``mspsf validate --scheduler``: the Monte Carlo batches and the analysis on a Dask cluster's workers,
the task path of the sweep, give the numbers of a run in this process."""

from __future__ import annotations

import json

import pytest

import mspsf.runs.mc_batches
from mspsf.cli import build_parser
from mspsf.runs.reference_update import main_update_reference
from mspsf.runs.validate_job import main_validate

distributed = pytest.importorskip("distributed")


def _args(root, *extra):
    return build_parser().parse_args(
        [
            "validate",
            "-q",
            "--no-check",
            *("-n", "20000", "--batches", "3", "--reference-photons", "9000"),
            *("--side-view-photons", "20000", "--volpath-spp", "64", "-b", "0.2"),
            *("--store", str(root / "store"), "--reports", str(root / "reports")),
            *extra,
        ]
    )


def _quantities(root) -> dict:
    (summary,) = (root / "reports").glob("*/summary.json")
    return {name: entry["value"] for name, entry in json.loads(summary.read_text())["quantities"].items()}


@pytest.mark.slow  # a local Dask cluster of two workers and two tiny validations: 1.5-5 min here
def test_the_cluster_runs_the_batches_and_the_numbers_are_those_of_a_run_here(tmp_path, monkeypatch):
    assert main_validate(_args(tmp_path / "here", "--workers", "1")) == 0

    def not_here(*args, **kwargs):
        raise AssertionError("a Monte Carlo batch was simulated in the parent, not on the cluster")

    monkeypatch.setattr(mspsf.runs.mc_batches, "simulate_batch", not_here)  # the workers keep theirs
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=50
    ) as cluster:
        assert main_validate(_args(tmp_path / "there", "--scheduler", cluster.scheduler_address)) == 0
    here, there = _quantities(tmp_path / "here"), _quantities(tmp_path / "there")
    assert len(here) > 20 and here == there


@pytest.mark.slow  # a local Dask cluster and a tiny reference update with two calibration runs: 1-3 min here
def test_the_reference_update_and_its_calibration_runs_go_to_the_cluster(tmp_path, monkeypatch):
    def not_here(*args, **kwargs):
        raise AssertionError("a Monte Carlo batch was simulated in the parent, not on the cluster")

    monkeypatch.setattr(mspsf.runs.mc_batches, "simulate_batch", not_here)
    reference = tmp_path / "reference.toml"
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=50
    ) as cluster:
        options = ["--update-reference", "--calibration-runs", "2", "--reference", str(reference)]
        args = _args(tmp_path, "--scheduler", cluster.scheduler_address, *options)
        args.no_check = False
        assert main_update_reference(args) == 0
    assert reference.stat().st_size > 1000


def test_workers_and_a_scheduler_are_not_given_together(tmp_path):
    with pytest.raises(ValueError, match="not both"):
        main_validate(_args(tmp_path, "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"))


def test_an_unreachable_scheduler_is_named_before_any_work(tmp_path):
    with pytest.raises(ValueError, match="no Dask scheduler reachable"):
        main_validate(_args(tmp_path, "--scheduler", "tcp://127.0.0.1:1"))
    assert not (tmp_path / "store").exists() or not any((tmp_path / "store").rglob("*.nc"))


def test_batches_simulated_by_workers_with_their_own_disks_come_back_to_this_store(tmp_path, monkeypatch):
    """A worker whose store at the same path is another folder (its own disk): each batch is simulated
    once, there, comes back and is saved in this process's store with its seed, which then serves the
    run without simulating anything here."""
    import json

    from mspsf.mc import TallyGrid
    from mspsf.runs.mc_batches import RunSpec, batch_task, run_batches, simulate_batch, simulate_on_cluster
    from mspsf.scene import HenyeyGreenstein, Medium, Tank
    from mspsf.store import Store

    elsewhere, simulated = tmp_path / "worker-disk", []

    def counted(spec, index, backend=None):
        simulated.append(index)
        return simulate_batch(spec, index, backend)

    def on_its_own_disk(root, *args, **kwargs):
        return batch_task(str(elsewhere), *args, **kwargs)

    monkeypatch.setattr(mspsf.runs.mc_batches, "simulate_batch", counted)  # the worker threads see it
    monkeypatch.setattr(mspsf.runs.mc_batches, "batch_task", on_its_own_disk)
    tank = Tank(Medium(0.0003, 0.2, HenyeyGreenstein(0.9)), length=20.0, width=10.0, height=10.0)
    spec = RunSpec(tank, 300, 3, 1, ("slice",), 5.0, TallyGrid())
    here = Store(tmp_path / "store")
    with distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=":0") as cluster:
        with distributed.Client(cluster) as client:
            simulate_on_cluster(client, [spec], here)
    assert sorted(simulated) == [0, 1, 2]
    assert all(Store(elsewhere).has("mc", spec.batch_key(i)) for i in range(3))
    for i in range(3):
        sidecar = json.loads(here.path("mc", spec.batch_key(i)).with_suffix(".json").read_text())
        assert sidecar["meta"] == {"seed": spec.batch_seed(i)}
    assert run_batches(spec, here).sizes["batch"] == 3 and sorted(simulated) == [0, 1, 2]
