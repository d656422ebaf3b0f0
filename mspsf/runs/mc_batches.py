"""Monte Carlo runs split into independent seed batches, each cached in the store.

A :class:`RunSpec` is a tank in equal batches (seeds ``seed * SEED_STRIDE + i``), each stored (kind ``mc``),
the stacked run too (``mc_run``); runs sharing a store simulate a batch once (docs/architecture.md).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import xarray as xr

from mspsf import __version__
from mspsf.scene import Tank
from mspsf.store import Store, content_key

SEED_STRIDE = 1_000_003
ENGINE_REVISION = 1
"""Bump when the engine's physics or tally definitions change, so stored batches are recomputed."""
STACK_REVISION = 1
"""Bump when :func:`stack_batches` changes what a stacked run holds, so stored runs are stacked again."""


@dataclass(frozen=True)
class RunSpec:
    """One Monte Carlo run: tank, photons in all (split into ``batches``), seed, tallies, filter, tally
    grid, engine (``"custom"`` or ``"mitsuba"``); ValueError for batches < 1 or photons < batches."""

    tank: Tank
    photons: int
    batches: int
    seed: int
    tallies: tuple[str, ...]
    max_angle: float | None
    grid: object  # mspsf.mc.TallyGrid; typed loosely so this module does not import the engine
    engine: str = "custom"
    filter_angles: tuple[float | None, ...] = ()
    """``slice_filters``' half-angles (degrees; None: no filter)."""

    def __post_init__(self) -> None:
        if self.batches < 1:
            raise ValueError(f"batches = {self.batches!r} is not valid; expected >= 1")
        if self.photons < self.batches:
            raise ValueError(f"photons = {self.photons!r} is fewer than batches = {self.batches}")

    @property
    def photons_per_batch(self) -> int:
        return math.ceil(self.photons / self.batches)

    def batch_seed(self, index: int) -> int:
        return self.seed * SEED_STRIDE + index

    def run_key(self) -> str:
        """Content key of the whole run (its batches' keys, in order)."""
        return content_key(
            {"batches": [self.batch_key(i) for i in range(self.batches)], "stacking": STACK_REVISION}
        )

    def batch_key(self, index: int) -> str:
        """Content key of batch ``index``: everything that determines it, the engine revision included."""
        described = {
            "tank": self.tank.to_dict(),
            "photons": self.photons_per_batch,
            "seed": self.batch_seed(index),
            "tallies": sorted(self.tallies),
            "max_angle": self.max_angle,
            "grid": dataclasses.asdict(self.grid),  # type: ignore[call-overload]
            "engine": [self.engine, __version__, ENGINE_REVISION],
        }
        if self.filter_angles:
            described["filter_angles"] = list(self.filter_angles)
        return content_key(described)


def simulate_batch(spec: RunSpec, index: int, backend: str | None = None) -> xr.Dataset:
    """Simulate batch ``index`` of ``spec`` (always; neither reads nor writes the store)."""
    from mspsf.mc import simulate

    result = simulate(
        spec.tank,
        spec.photons_per_batch,
        spec.batch_seed(index),
        tallies=spec.tallies,
        max_angle=spec.max_angle,
        backend=backend,
        progress=False,
        grid=spec.grid,
        engine=spec.engine,
        filter_angles=spec.filter_angles,
    )
    return result.to_dataset()


def batch_dataset(
    spec: RunSpec, index: int, store: Store, backend: str | None = None
) -> tuple[xr.Dataset, bool]:
    """Batch ``index`` from the store, else simulated and saved; and whether it was stored already."""
    return store.obtain(
        "mc",
        spec.batch_key(index),
        lambda: simulate_batch(spec, index, backend),
        meta={"seed": spec.batch_seed(index)},
    )


def stack_batches(spec: RunSpec, datasets: list[xr.Dataset]) -> xr.Dataset:
    """The batches (index order) stacked along a new ``batch`` dimension, with the run's attributes."""
    stacked = xr.concat(datasets, dim="batch", compat="override", combine_attrs="override", coords="minimal")
    stacked.attrs["photons"] = spec.photons_per_batch * spec.batches
    stacked.attrs["batches"] = spec.batches
    stacked.attrs["seed"] = spec.seed
    stacked.attrs["seconds"] = float(sum(float(d.attrs["seconds"]) for d in datasets))
    stacked.attrs["batch_seconds"] = [float(d.attrs["seconds"]) for d in datasets]
    return stacked


def run_batches(
    spec: RunSpec,
    store: Store,
    *,
    backend: str | None = None,
    on_batch: Callable[[xr.Dataset, bool], None] | None = None,
) -> xr.Dataset:
    """All batches of ``spec`` along ``batch`` (stored or simulated); ``on_batch(ds, cached)`` after each."""
    whole = store.load("mc_run", spec.run_key())
    if whole is not None:
        if on_batch is not None:
            for index in range(spec.batches):
                on_batch(whole.isel(batch=index), True)
        return whole
    datasets: dict[int, xr.Dataset] = {}
    later = []
    for index in range(spec.batches):
        if store.busy("mc", spec.batch_key(index)):
            later.append(index)
            continue
        datasets[index] = _one_batch(spec, index, store, backend, on_batch)
    for index in later:
        datasets[index] = _one_batch(spec, index, store, backend, on_batch)
    stacked = stack_batches(spec, [datasets[index] for index in range(spec.batches)])
    if not store.has("mc_run", spec.run_key()):  # another process may have stored it meanwhile
        store.save("mc_run", spec.run_key(), stacked)
    return stacked


def _one_batch(
    spec: RunSpec,
    index: int,
    store: Store,
    backend: str | None,
    on_batch: Callable[[xr.Dataset, bool], None] | None,
) -> xr.Dataset:
    dataset, cached = batch_dataset(spec, index, store, backend)
    if on_batch is not None:
        on_batch(dataset, cached)
    return dataset


def set_threads(threads: int | None) -> None:
    """Dr.Jit's thread count in this process set to ``threads`` (unchanged for None)."""
    if threads is None:
        return
    import drjit as dr  # mspsf is imported (this module's package), so DRJIT_LIBLLVM_PATH is set

    if dr.thread_count() != threads:
        dr.set_thread_count(threads)


def batch_task(
    root: str, spec: RunSpec, index: int, backend: str | None = None, threads: int | None = None
) -> xr.Dataset:
    """Dask task: batch ``index`` from the store at ``root``, else simulated (``threads``) and saved."""
    set_threads(threads)
    return batch_dataset(spec, index, Store(root), backend)[0]


def batch_task_key(spec: RunSpec, index: int) -> str:
    """The Dask key of :func:`batch_task`: one task per batch, whichever job asks."""
    return f"mspsf-mc-{spec.batch_key(index)}"


def simulate_on_cluster(
    client: Any,
    specs: Iterable[RunSpec],
    store: Store,
    backend: str | None = None,
    on_done: Callable[[], None] | None = None,
) -> None:
    """Every batch ``store`` lacks simulated as :func:`batch_task` on ``client``'s cluster and saved
    as it comes back; ``on_done()`` after each; a task's error is raised here, the rest cancelled."""
    from distributed import as_completed

    futures = {}
    for spec in specs:
        if store.has("mc_run", spec.run_key()):
            continue
        for index in range(spec.batches):
            key = spec.batch_key(index)
            if key not in futures and not store.has("mc", key):
                task = client.submit(
                    batch_task, str(store.root), spec, index, backend, key=batch_task_key(spec, index)
                )
                futures[key] = (task, spec.batch_seed(index))
    tasks = {task: (key, seed) for key, (task, seed) in futures.items()}
    try:
        for task in as_completed(list(tasks)):
            key, seed = tasks[task]
            if store.has("mc", key):  # saved by a worker that shares the store: nothing to send
                if (error := task.exception()) is not None:
                    raise error
            else:
                dataset = task.result()
                store.obtain("mc", key, lambda data=dataset: data, meta={"seed": seed})
            task.release()
            if on_done is not None:
                on_done()
    except BaseException:
        client.cancel(list(tasks))
        raise
