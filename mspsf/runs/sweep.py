"""Parameter sweeps: the Monte Carlo, the fits and the model's errors over a grid of media and tanks.

A sweep (:mod:`mspsf.runs.sweep_spec`) is a list of points; each point is one tank simulated in
``batches`` seed batches, exactly like a validation run (:mod:`mspsf.runs.mc_batches`: batch ``i``
uses the seed ``seed * 1000003 + i`` and is stored under the content key of its scene, photons,
seed, tallies, grid and engine version). Execution is a set of tasks:

* one **batch task** per (point, seed batch): load the batch from the store or simulate it and save
  it at once (atomically, with a checksum sidecar). A large point therefore spreads over workers,
  and the batches stack into exactly the dataset :func:`~mspsf.runs.mc_batches.run_batches` gives.
* one **analysis task** per point, depending on its batch tasks: the FWHM of the ``slice`` tally
  (the paper's estimator) and of the scattered fluence at the sweep's distances against
  :func:`mspsf.model.spread_fwhm` (2/3 factor, 8/b shift), the s0/k fit and c_eff / c, done as in
  :func:`mspsf.runs.validation.analyse`. Its small result is stored too, keyed by the point's batch
  keys and the analysis settings.

Tasks run in this process (default), on a local Dask cluster (``workers=N``) or on an existing Dask
distributed scheduler (``scheduler="tcp://host:port"``; the workers must see the store at the same
path, e.g. on a shared file system, or their batches are cached only on their own disks). A killed
sweep restarted recomputes only the batches and analyses that are not in the store; a corrupted
store file fails its checksum and is recomputed. A worker that dies has its tasks rerun elsewhere by
Dask; a point whose parameters are invalid, or whose task raises, is recorded in the ``error``
variable and the sweep goes on.

Dr.Jit threads: each task sets its process's Dr.Jit thread count (``drjit.set_thread_count``) to
``threads``, by default ``cpu_count // workers`` on a local cluster (1 each for 2 workers on 2
cores, whose worker processes run one task at a time) and Dr.Jit's own default (all cores) on an
external scheduler, whose workers should then be started with one thread each
(``dask worker tcp://HOST:PORT --nthreads 1``). In-process runs keep Dr.Jit's default unless
``threads`` is given. The thread count does not change the results: each photon's random stream
depends only on its index and the batch seed, and the tallies are order-independent integer sums.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from tqdm import tqdm

from mspsf import __version__, cli_checks, job_budget, model
from mspsf import validate as va
from mspsf.model.diffusion import diffusion_axis, diffusion_fwhm, transport_depth
from mspsf.runs.mc_batches import (
    ENGINE_REVISION,
    RunSpec,
    batch_dataset,
    batch_task,
    batch_task_key,
    set_threads,
    stack_batches,
)
from mspsf.runs.sweep_spec import PARAMETERS, SweepPoint, SweepSpec, load_sweep
from mspsf.runs.transport_theory import plane_fwhm, plane_tallies_for_dataset
from mspsf.store import Store, content_key
from mspsf.validate import small_angle as va_saa
from mspsf.validate.radial_moments import radial_second_moment, second_moment_table
from mspsf.version import code_version

__all__ = [
    "ANALYSIS_REVISION",
    "add_sweep_arguments",
    "analyse_point",
    "load_sweep",
    "main_sweep",
    "run_sweep",
    "sweep_key",
]

ANALYSIS_REVISION = 5
"""Bump when the per-point analysis changes, so stored point results are recomputed."""
POINT_KIND = "sweep_point"
SWEEP_KIND = "sweep"
log = logging.getLogger(__name__)

# name -> (has a distance dim, is text, units, long name)
VARIABLES: dict[str, tuple[bool, bool, str, str]] = {
    "s0": (False, False, "mean free paths", "fitted shift of the slice FWHM onset"),
    "s0_low": (
        False,
        False,
        "mean free paths",
        "s0, low end of the 95 % jackknife-t interval over the batches",
    ),
    "s0_high": (
        False,
        False,
        "mean free paths",
        "s0, high end of the 95 % jackknife-t interval over the batches",
    ),
    "k": (False, False, "1", "fitted factor on the eq. 1 variance (paper: 2/3)"),
    "k_low": (False, False, "1", "k, low end of the 95 % jackknife-t interval over the batches"),
    "k_high": (False, False, "1", "k, high end of the 95 % jackknife-t interval over the batches"),
    "fit_reason": (False, True, "", "why s0 and k are NaN (empty when fitted)"),
    "c_eff_over_c": (False, False, "1", "effective attenuation of the axial energy density over c"),
    "c_eff_over_c_low": (
        False,
        False,
        "1",
        "c_eff / c, low end of the 95 % jackknife-t interval over the batches",
    ),
    "c_eff_over_c_high": (
        False,
        False,
        "1",
        "c_eff / c, high end of the 95 % jackknife-t interval over the batches",
    ),
    "attenuation_reason": (False, True, "", "why c_eff / c is NaN (empty when fitted)"),
    "fwhm_mc": (True, False, "mm", "FWHM of the slice tally (the paper's estimator)"),
    "fwhm_mc_low": (
        True,
        False,
        "mm",
        "slice FWHM, low end of the 95 % jackknife-t interval over the batches",
    ),
    "fwhm_mc_high": (
        True,
        False,
        "mm",
        "slice FWHM, high end of the 95 % jackknife-t interval over the batches",
    ),
    "fwhm_reason": (True, True, "", "why the slice FWHM is NaN (empty when measured)"),
    "fwhm_model": (True, False, "mm", "model FWHM, mspsf.model.spread_fwhm (2/3 factor, 8/b shift)"),
    "fwhm_rel_error": (True, False, "1", "(slice FWHM - model FWHM) / slice FWHM"),
    "fwhm_scattered_mc": (True, False, "mm", "FWHM of the scattered fluence"),
    "fwhm_scattered_mc_low": (True, False, "mm", "scattered-fluence FWHM, low end of the 95 % interval"),
    "fwhm_scattered_mc_high": (True, False, "mm", "scattered-fluence FWHM, high end of the 95 % interval"),
    "fwhm_scattered_rel_error": (True, False, "1", "(scattered-fluence FWHM - model) / that FWHM"),
    "fwhm_saa": (True, False, "mm", "SAA FWHM of the scattered fluence on the MC's bins"),
    "fwhm_saa_rel_error": (True, False, "1", "(scattered-fluence FWHM - SAA FWHM) / that FWHM"),
    "r2_mc": (True, False, "mm", "radial second-moment radius of the scattered fluence within |z| <= S"),
    "r2_mc_low": (True, False, "mm", "r2_mc, low end of the 95 % jackknife-t interval over the batches"),
    "r2_mc_high": (True, False, "mm", "r2_mc, high end of the 95 % jackknife-t interval over the batches"),
    "r2_model": (True, False, "mm", "same for the model's Gaussian (sigma = FWHM / 2.35482); 0 before 8/b"),
    "r2_model_rel_error": (True, False, "1", "(r2_mc - r2_model) / r2_mc"),
    "r2_saa": (True, False, "mm", "the same of the SAA's binned scattered irradiance"),
    "r2_saa_rel_error": (True, False, "1", "(r2_mc - r2_saa) / r2_mc"),
    "r2_full_mc": (True, False, "mm", "radial second-moment radius over the whole laser-plane profile"),
    "r2_full_saa": (True, False, "mm", "the same of the SAA (no sideways light: far below the MC's)"),
    "c_eff_over_c_saa": (False, False, "1", "c_eff / c of the SAA's axis reading over the MC's range"),
    "fwhm_diffusion": (True, False, "mm", "FWHM of the slab diffusion fluence, mspsf.model.diffusion"),
    "c_eff_over_c_diffusion": (False, False, "1", "c_eff / c of diffusion's axis reading, MC's range"),
    "fwhm_diffusion_rel_error": (True, False, "1", "(scattered-fluence FWHM - diffusion FWHM) / that FWHM"),
    "fwhm_transport": (True, False, "mm", "slice FWHM of the transport solution on the MC's bins (NaN: off)"),
    "fwhm_transport_rel_error": (True, False, "1", "(slice FWHM - transport FWHM) / slice FWHM"),
    "fwhm_scattered_transport": (True, False, "mm", "scattered-fluence FWHM of the transport solution"),
    "fwhm_scattered_transport_rel_error": (True, False, "1", "(scattered-fluence FWHM - transport) / that"),
    "transport_depth": (True, False, "1", "(a + b (1 - g)) S, depth in transport mean free paths"),
    "before_onset": (True, False, "1", "1 where the distance is below the model's onset 8/b (model FWHM 0)"),
    "events_per_photon": (False, False, "1", "scattering events per launched photon"),
    "truncated_photons": (False, False, "1", "photons stopped by the engine's max_events guard"),
    "error": (False, True, "", "why the point failed (empty when it ran)"),
}


# ---------------------------------------------------------------------------------------- analysis
def _options(spec: SweepSpec) -> dict[str, Any]:
    return {"distances": list(spec.distances), **spec.analysis}


def analyse_point(run: RunSpec, stacked: xr.Dataset, options: dict[str, Any]) -> xr.Dataset:
    """Fits and model errors of one point from its stacked batches (see the module docstring).

    ``options``: ``distances`` (mm), ``fwhm_error_floor``, ``transport`` (solve the
    transport equation for the point, :func:`_transport_columns`). Returns 0-d variables and
    ``(distance,)`` variables named as in :data:`VARIABLES` (all but ``error``). A fit that cannot be
    made (e.g. the fit range from 10/b lies beyond the tank) is NaN with its reason.
    """
    medium = run.tank.medium
    b, c = medium.scattering, medium.extinction
    distances = np.asarray(options["distances"], dtype=np.float64)
    slab_options = va.SlabOptions(
        relative_error_floor=float(options["fwhm_error_floor"]), attenuation_weighted=False
    )
    with warnings.catch_warnings():  # NaN widths of empty profiles are reported via their reasons
        warnings.simplefilter("ignore", RuntimeWarning)
        fit = va.shift_factor_from_dataset(
            stacked,
            va.default_distances(stacked["x"].values),
            variable="slice",
            options=slab_options,
        )
        s0, k = fit.quantities().values()
        low, high = va.scene_fit_range(c, run.tank.length)
        if low < high:
            attenuation = va.attenuation_from_dataset(stacked, fit_range=(low, high), options=slab_options)
            ratio, attenuation_reason = list(attenuation.quantities().values())[1], attenuation.reason
        else:
            attenuation_reason = (
                f"no attenuation fit: the range starts at 3/c = {low:.4g} mm, beyond length - 10 mm = "
                f"{run.tank.length - 10.0:.4g} mm"
            )
            ratio = va.Estimate.failed(attenuation_reason)
        widths = va.widths_from_dataset(stacked, distances, variable="slice", statistics=("fwhm",))
        scattered = va.widths_from_dataset(
            stacked, distances, variable="fluence_scattered", statistics=("fwhm",)
        )
        model_fwhm = model.spread_fwhm(distances, medium)
        mc = widths["fwhm"].values
        mc_scattered = scattered["fwhm"].values
        rel = (mc - model_fwhm) / mc
        rel_scattered = (mc_scattered - model_fwhm) / mc_scattered
        fit_range = (low, high) if low < high else None
        theories = _second_theory(stacked, distances, mc_scattered, model_fwhm, fit_range)
        theories.update(
            _transport_columns(stacked, distances, mc, mc_scattered, bool(options.get("transport", False)))
        )
    d = ("distance",)
    photons = run.photons_per_batch * run.batches
    return xr.Dataset(
        {
            "s0": s0.value,
            "s0_low": s0.low,
            "s0_high": s0.high,
            "k": k.value,
            "k_low": k.low,
            "k_high": k.high,
            "fit_reason": fit.reason or s0.reason,
            "c_eff_over_c": ratio.value,
            "c_eff_over_c_low": ratio.low,
            "c_eff_over_c_high": ratio.high,
            "attenuation_reason": attenuation_reason or ratio.reason,
            "fwhm_mc": (d, mc),
            "fwhm_mc_low": (d, widths["fwhm_low"].values),
            "fwhm_mc_high": (d, widths["fwhm_high"].values),
            "fwhm_reason": (d, np.array([str(r) for r in widths["fwhm_reason"].values], dtype=object)),
            "fwhm_model": (d, model_fwhm),
            "fwhm_rel_error": (d, rel),
            "fwhm_scattered_mc": (d, mc_scattered),
            "fwhm_scattered_mc_low": (d, scattered["fwhm_low"].values),
            "fwhm_scattered_mc_high": (d, scattered["fwhm_high"].values),
            "fwhm_scattered_rel_error": (d, rel_scattered),
            **theories,
            "before_onset": (d, (distances < 8.0 / b).astype(np.float64)),
            "events_per_photon": float(stacked["events"].sum()) / photons,
            "truncated_photons": float(stacked["truncated_photons"].sum()),
        },
        coords={"distance": distances},
    )


def _second_theory(
    stacked: xr.Dataset,
    distances: np.ndarray,
    mc_fwhm: np.ndarray,
    model_fwhm: np.ndarray,
    fit_range: tuple[float, float] | None,
) -> dict[str, Any]:
    """The SAA and diffusion beside the paper's model: FWHM, second-moment radii, c_eff / c, errors.

    The radius is the radial second moment of the scattered fluence within the 45 degree cone
    ``|z| <= S`` (:mod:`mspsf.validate.radial_moments`); over the whole profile the MC's is set by
    light scattered sideways near the entry, which neither theory describes.
    """
    d = ("distance",)
    medium, length = va.medium_from_dataset(stacked), json.loads(stacked.attrs["tank"])["length"]
    diffusion = diffusion_fwhm(medium, distances, length)
    saa = va_saa.saa_table_for_dataset(stacked, distances, fit_range=fit_range)
    cone = second_moment_table(stacked, distances, cone=True)
    full = second_moment_table(stacked, distances)
    z = stacked["z"].values
    sigma = model_fwhm / va.GAUSSIAN_FWHM
    r2_model = np.array(
        [
            radial_second_moment(z, np.exp(-0.5 * (z / s) ** 2), window=float(S)).value if s > 0 else 0.0
            for s, S in zip(sigma, distances, strict=True)
        ]
    )
    r2 = cone["r2"].values
    return {
        "fwhm_saa": (d, saa["fwhm"].values),
        "fwhm_saa_rel_error": (d, va_saa.relative_error(mc_fwhm, saa["fwhm"].values)),
        "r2_mc": (d, r2),
        "r2_mc_low": (d, cone["r2_low"].values),
        "r2_mc_high": (d, cone["r2_high"].values),
        "r2_model": (d, r2_model),
        "r2_model_rel_error": (d, va_saa.relative_error(r2, r2_model)),
        "r2_saa": (d, saa["r2_cone"].values),
        "r2_saa_rel_error": (d, va_saa.relative_error(r2, saa["r2_cone"].values)),
        "r2_full_mc": (d, full["r2"].values),
        "r2_full_saa": (d, saa["r2"].values),
        "c_eff_over_c_saa": float(saa["c_eff_over_c"].item()),
        "fwhm_diffusion": (d, diffusion),
        "c_eff_over_c_diffusion": _diffusion_ratio(stacked, medium, length, fit_range),
        "fwhm_diffusion_rel_error": (d, va_saa.relative_error(mc_fwhm, diffusion)),
        "transport_depth": (d, transport_depth(medium, distances)),
    }


def _transport_columns(
    stacked: xr.Dataset, distances: np.ndarray, mc: np.ndarray, mc_scattered: np.ndarray, enabled: bool
) -> dict[str, Any]:
    """The transport solution's slice and scattered-fluence FWHMs on the point's bins and the MC's
    errors against them (:mod:`mspsf.runs.transport_theory`, one solve, about 10-15 s); NaN unless
    ``enabled`` (the sweep file's ``analysis.transport``)."""
    d = ("distance",)
    if enabled:
        plane = plane_tallies_for_dataset(stacked, distances)
        slice_fwhm, scattered = (plane_fwhm(plane, distances, v) for v in ("slice", "fluence_scattered"))
    else:
        slice_fwhm = scattered = np.full(distances.shape, math.nan)
    return {
        "fwhm_transport": (d, slice_fwhm),
        "fwhm_transport_rel_error": (d, va_saa.relative_error(mc, slice_fwhm)),
        "fwhm_scattered_transport": (d, scattered),
        "fwhm_scattered_transport_rel_error": (d, va_saa.relative_error(mc_scattered, scattered)),
    }


def _diffusion_ratio(stacked: xr.Dataset, medium, length: float, fit_range) -> float:
    """c_eff / c of :func:`mspsf.model.diffusion.diffusion_axis` at the axis bins, fitted like the MC's."""
    if fit_range is None:
        return math.nan
    x = stacked["x"].values
    keep = (x >= fit_range[0]) & (x <= fit_range[1])
    axis = diffusion_axis(medium, x[keep], length, float(stacked.attrs.get("axis_radius_mm", 1.0)))
    fit = va.fit_attenuation(x[keep], axis, extinction=medium.extinction, fit_range=fit_range)
    return fit.ratio.value


def _analysis_key(run: RunSpec, options: dict[str, Any]) -> str:
    return content_key(
        {
            "batches": [run.batch_key(i) for i in range(run.batches)],
            "options": options,
            "analysis": [__version__, ANALYSIS_REVISION],
        }
    )


def sweep_key(spec: SweepSpec) -> str:
    """Content key of the whole sweep's result dataset in the store (kind ``"sweep"``)."""
    return content_key({"spec": spec.to_dict(), "engine": [__version__, ENGINE_REVISION, ANALYSIS_REVISION]})


# ------------------------------------------------------------------------------------------- tasks
def analysis_task(run: RunSpec, options: dict[str, Any], *batches: xr.Dataset) -> xr.Dataset:
    """Task: :func:`analyse_point` of the stacked ``batches`` (in index order, what the point's
    :func:`~mspsf.runs.mc_batches.batch_task` tasks returned)."""
    return analyse_point(run, stack_batches(run, list(batches)), options)


def _message(error: BaseException) -> str:
    return f"{type(error).__name__}: {error}"


class _Progress:
    """Two bars: points finished (analysed, loaded or failed) and photons simulated or loaded."""

    def __init__(self, points: int, photons: int, enabled: bool) -> None:
        opts = {"disable": not enabled, "file": sys.stderr, "dynamic_ncols": True}
        self.points = tqdm(total=points, desc="sweep points", unit="point", position=0, **opts)
        self.photons = tqdm(
            total=photons, desc="photons", unit="photon", unit_scale=True, position=1, leave=False, **opts
        )
        self.failed = 0

    def point(self, failed: bool = False) -> None:
        self.failed += failed
        if self.failed:
            self.points.set_postfix_str(f"{self.failed} failed")
        self.points.update()

    def close(self) -> None:
        self.photons.close()
        self.points.close()


# --------------------------------------------------------------------------------------- execution
def run_sweep(
    spec: SweepSpec,
    store: Store,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    backend: str | None = None,
    threads: int | None = None,
    on_point: Callable[[SweepPoint, xr.Dataset | None], None] | None = None,
) -> xr.Dataset:
    """Run (or load from ``store``) every point of ``spec`` and return the sweep's Dataset.

    Parameters
    ----------
    spec : SweepSpec
        From :func:`load_sweep`.
    store : Store
        Where batches, point results and the final dataset (kind ``"sweep"``, key :func:`sweep_key`)
        are kept.
    workers : int, optional
        Run the tasks on a local Dask cluster of this many worker processes (one task each at a time).
    scheduler : str, optional
        Address of an existing Dask distributed scheduler (``tcp://host:port``) instead.
    progress : bool
        Show progress bars over points and photons (stderr).
    backend : {"llvm", "cuda"} or None
        Dr.Jit backend of the Monte Carlo.
    threads : int, optional
        Dr.Jit threads per process running tasks (default: see the module docstring).
    on_point : callable, optional
        ``on_point(point, result_or_None)`` after each point finishes (None: it failed).

    Returns
    -------
    xarray.Dataset
        Dimensions ``spec.dims`` (the swept parameters, or ``point``) and ``distance``; variables of
        :data:`VARIABLES`; the fixed parameters as scalar coordinates; the sweep file, seed, batches
        and code version in the attributes. It is also saved in the store.
    """
    if workers is not None and scheduler is not None:
        raise ValueError("give workers (a local Dask cluster) or scheduler (an existing one), not both")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers = {workers!r} is not valid; expected an integer >= 1")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise ValueError(f"threads = {threads!r} is not valid; expected an integer >= 1")
    options = _options(spec)
    points = spec.points()
    results: dict[tuple[int, ...], xr.Dataset] = {}
    errors: dict[tuple[int, ...], str] = {}
    todo: list[tuple[SweepPoint, RunSpec, str]] = []
    for point in points:
        try:
            run = spec.run_spec(point)
        except ValueError as error:
            errors[point.index] = _message(error)
            continue
        todo.append((point, run, _analysis_key(run, options)))

    pending = []
    for point, run, key in todo:
        cached = store.load(POINT_KIND, key)
        if cached is not None:
            results[point.index] = cached
        else:
            pending.append((point, run, key))
    photons = {r.batch_key(i): r.photons_per_batch for _, r, _ in pending for i in range(r.batches)}
    bar = _Progress(len(points), sum(photons.values()), progress)
    for point in points:
        if point.index in results or point.index in errors:
            bar.point(failed=point.index in errors)
            if on_point is not None:
                on_point(point, results.get(point.index))

    def finished(point: SweepPoint, key: str, result: xr.Dataset | None, error: str = "") -> None:
        if result is not None:
            store.save(POINT_KIND, key, result, meta={"point": point.params})
            results[point.index] = result
        else:
            errors[point.index] = error
            log.warning("sweep point %s failed: %s", point.label(), error)
        bar.point(failed=result is None)
        if on_point is not None:
            on_point(point, result)

    try:
        if pending and workers is None and scheduler is None:
            set_threads(threads)
            _run_in_process(pending, options, store, backend, bar, finished)
        elif pending:
            if threads is None and workers is not None:
                threads = max(1, (os.cpu_count() or 1) // workers)
            _run_dask(pending, options, store, backend, threads, workers, scheduler, bar, finished)
    finally:
        bar.close()
    dataset = assemble(spec, results, errors)
    store.save(SWEEP_KIND, sweep_key(spec), dataset, meta={"name": spec.name})
    return dataset


def _run_in_process(pending, options, store, backend, bar, finished) -> None:
    seen: set[str] = set()
    for point, run, key in pending:
        try:
            datasets = []
            for index in range(run.batches):
                dataset, _ = batch_dataset(run, index, store, backend)
                datasets.append(dataset)
                if run.batch_key(index) not in seen:
                    seen.add(run.batch_key(index))
                    bar.photons.update(run.photons_per_batch)
            result = analyse_point(run, stack_batches(run, datasets), options)
        except Exception as error:  # a point that fails is recorded; KeyboardInterrupt still stops
            finished(point, key, None, _message(error))
        else:
            finished(point, key, result)


def _run_dask(pending, options, store, backend, threads, workers, scheduler, bar, finished) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise RuntimeError(
            "workers / scheduler need Dask distributed: pip install 'dask[distributed]'"
        ) from None

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",
            silence_logs=logging.ERROR,
        )
    client = Client(cluster if cluster is not None else scheduler)
    try:
        root = str(store.root)
        batch_futures: dict[str, Any] = {}
        analysis: dict[Any, list[tuple[SweepPoint, str]]] = {}  # points with equal keys share a task
        for point, run, key in pending:
            futures = []
            for index in range(run.batches):
                bkey = run.batch_key(index)
                if bkey not in batch_futures:
                    batch_futures[bkey] = client.submit(
                        batch_task, root, run, index, backend, threads, key=batch_task_key(run, index)
                    )
                futures.append(batch_futures[bkey])
            future = client.submit(analysis_task, run, options, *futures, key=f"mspsf-point-{key}")
            analysis.setdefault(future, []).append((point, key))
        photons = {
            batch_futures[r.batch_key(i)]: r.photons_per_batch
            for _, r, _ in pending
            for i in range(r.batches)
        }
        batch_futures.clear()
        for future in as_completed([*photons, *analysis]):
            if future in photons:  # its data stays on the workers until the point's analysis has run
                bar.photons.update(photons.pop(future))
                continue
            try:
                result, message = future.result(), ""
            except Exception as error:
                result, message = None, _message(error)
            for point, key in analysis[future]:
                finished(point, key, result, message)
            future.release()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------------------------------- assembly
def assemble(
    spec: SweepSpec, results: dict[tuple[int, ...], xr.Dataset], errors: dict[tuple[int, ...], str]
) -> xr.Dataset:
    """The sweep's Dataset from per-point results (by index) and per-point error messages.

    Values are copied into fresh float64 / str arrays, so the result does not depend on whether a
    point was computed now or loaded from the store.
    """
    distances = np.asarray(spec.distances, dtype=np.float64)
    shape = spec.shape
    arrays: dict[str, np.ndarray] = {}
    for name, (has_distance, text, _, _) in VARIABLES.items():
        full = (*shape, distances.size) if has_distance else shape
        arrays[name] = np.full(full, "", dtype=object) if text else np.full(full, math.nan)
    for index, result in results.items():
        for name, (_, text, _, _) in VARIABLES.items():
            if name == "error":
                continue
            values = np.asarray(result[name].values)
            if not text:
                arrays[name][index] = values.astype(np.float64)
            elif values.ndim == 0:
                arrays[name][index] = str(values.item())
            else:
                arrays[name][index] = np.array([str(v) for v in values], dtype=object)
    for index, message in errors.items():
        arrays["error"][index] = message
    dims = spec.dims
    data_vars = {
        name: (
            (*dims, "distance") if has_distance else dims,
            arrays[name],
            {"units": units, "long_name": long},
        )
        for name, (has_distance, _, units, long) in VARIABLES.items()
    }
    coords: dict[str, Any] = {"distance": ("distance", distances, {"units": "mm"})}
    points = spec.points()
    for name, (_, unit, description) in PARAMETERS.items():
        attrs = {"units": unit, "long_name": description} if unit else {"long_name": description}
        if spec.grid is not None and name in spec.grid:
            values = np.array(spec.grid[name], dtype=object if name == "phase" else None)
            coords[name] = (name, values, attrs)
        elif spec.grid is None and name in spec.swept:
            values = np.array([p.params[name] for p in points], dtype=object if name == "phase" else None)
            coords[name] = ("point", values, attrs)
        else:
            coords[name] = ((), spec.fixed[name], attrs)
    if spec.grid is None:
        coords["point"] = ("point", np.arange(len(points)))
    failed = int(sum(1 for m in arrays["error"].ravel() if m))
    attrs = {
        "title": f"mspsf parameter sweep {spec.name!r}",
        "sweep_toml": spec.text,
        "code_version": code_version(),
        "engine": f"{__version__} revision {ENGINE_REVISION}, analysis revision {ANALYSIS_REVISION}",
        "mc_engine": spec.engine,
        "seed": spec.seed,
        "batches": spec.batches,
        "max_angle_deg": "none" if spec.max_angle is None else spec.max_angle,
        "tally_grid_mm": str(spec.tally),
        "dz_mm": float(spec.tally["dz"]),
        "fwhm_error_floor": float(spec.analysis["fwhm_error_floor"]),
        "failed_points": failed,
        "model": "mspsf.model.spread_fwhm: FWHM = 2.35482 w(S - 8/b), w^2 = 2/3 eq. 1 with exact <theta^2>",
        "estimator": "FWHM of the slice tally (weight at scattering events within max_angle of +x)",
        "second_theory": "mspsf.model.small_angle (SAA, angles='sphere') on the MC's bins and estimators",
    }
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


# --------------------------------------------------------------------------------------------- CLI
def add_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mspsf sweep SWEEP.toml``."""
    parser.add_argument("sweep", help="sweep file (TOML), e.g. examples/sweep_b_g.toml")
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", "-j", type=int, default=None, help="run on a local Dask cluster of N workers"
    )
    where.add_argument(
        "--scheduler", default=None, help="run on an existing Dask scheduler (tcp://HOST:PORT)"
    )
    parser.add_argument("--threads", type=int, default=None, help="Dr.Jit threads per Dask worker")
    parser.add_argument("--store", default=None, help="result cache folder (default $MSPSF_STORE or ./store)")
    parser.add_argument("--reports", default="reports", help="folder for reports/sweep-<name>/")
    parser.add_argument("--backend", choices=["llvm", "cuda"], default=None)
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bars")
    job_budget.add_yes_argument(parser)


ANALYSIS_SECONDS_PER_POINT = 5.0
"""Analysis of one sweep point (profiles, widths, fits), s, on this 2-core machine (an upper estimate)."""


def sweep_estimate(spec: SweepSpec) -> job_budget.JobEstimate:
    """The sweep's estimated wall time: every point's Monte Carlo (:func:`mspsf.job_budget.mc_seconds`)
    and its analysis, as if nothing were in the store yet."""
    runs = [spec.run_spec(point) for point in spec.points()]
    seconds = sum(
        job_budget.mc_seconds(run.tank, run.photons, run.engine) + ANALYSIS_SECONDS_PER_POINT for run in runs
    )
    photons = sum(run.photons for run in runs)
    return job_budget.JobEstimate(f"sweep: {len(runs)} points, {photons:.3g} photons in all", seconds)


def main_sweep(args: argparse.Namespace) -> int:
    """Run ``mspsf sweep``: write ``sweep.nc`` and the map figures; 0 when every point ran, else 1."""
    from mspsf.reports.sweep_figures import write_sweep_figures

    spec = load_sweep(args.sweep)
    invalid = spec.invalid_points()
    messages = list(dict.fromkeys(message for _, message in invalid))
    if len(messages) == 1 and len(invalid) == len(spec.points()):  # e.g. a [fixed] value: say it once
        raise ValueError(f"sweep file {args.sweep}: every point ({len(invalid)}): {messages[0]}")
    if invalid:
        listed = "; ".join(f"{point.label()}: {message}" for point, message in invalid[:3])
        more = f" (and {len(invalid) - 3} more)" if len(invalid) > 3 else ""
        raise ValueError(f"sweep file {args.sweep}: {len(invalid)} invalid points: {listed}{more}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers!r} is not valid; valid: an integer >= 1")
    if args.threads is not None and args.threads < 1:
        raise ValueError(f"--threads = {args.threads!r} is not valid; valid: an integer >= 1")
    store = Store(cli_checks.store_folder(args.store))
    out = cli_checks.writable_folder(Path(args.reports) / f"sweep-{spec.name}", "--reports")
    if args.scheduler is not None:
        cli_checks.scheduler(args.scheduler)
    job_budget.announce(sweep_estimate(spec), go_on=args.yes)
    start = time.perf_counter()
    dataset = run_sweep(
        spec,
        store,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.quiet,
        backend=args.backend,
        threads=args.threads,
    )
    seconds = time.perf_counter() - start
    dataset.to_netcdf(out / "sweep.nc", engine="h5netcdf")
    figures = write_sweep_figures(dataset, out)
    failed = [m for m in dataset["error"].values.ravel() if m]
    for message in sorted(set(failed)):
        print(f"failed: {message}", file=sys.stderr)
    print(
        f"{dataset['error'].size - len(failed)} of {dataset['error'].size} points in {seconds:.0f} s; "
        f"dataset: {out / 'sweep.nc'} (store: {store.path(SWEEP_KIND, sweep_key(spec))})"
    )
    for path in figures:
        print(f"figure: {path}")
    return 1 if failed else 0
