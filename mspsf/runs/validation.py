"""The validation run: Monte Carlo per b -> widths and fits -> report and the reference check.

The one module calling the engine and the analysis together: every b's runs in seed batches (cached in
the store), then the checked quantities and the report's tables. Estimators: docs/validation.md.
"""

from __future__ import annotations

import dataclasses
import importlib.resources
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr
from tqdm import tqdm

from mspsf import job_budget, model
from mspsf import validate as va
from mspsf.mc.run_args import check_filter_angles
from mspsf.mc.tallies import NO_FILTER
from mspsf.runs.analysis_pool import AnalysisPool
from mspsf.runs.claims import claims_rows
from mspsf.runs.engine_crosscheck import compare_engines, crosscheck_specs
from mspsf.runs.mc_batches import RunSpec, run_batches, simulate_on_cluster
from mspsf.runs.progress_messages import messages_above_bars
from mspsf.runs.radial_validation import radial_convergence, radial_results
from mspsf.runs.side_views import (
    VOLPATH_RENDERS,
    side_view_analysis,
    side_view_specs,
    uncached_volpath_renders,
)
from mspsf.runs.validation_theories import section, theory_rows
from mspsf.scene import HenyeyGreenstein, Medium, Tank
from mspsf.store import Store

QUICK_PHOTONS = 10_000_000
REFERENCE_PHOTONS = 30_000_000
REFERENCE_FILE = importlib.resources.files("mspsf") / "data" / "reference.toml"
"""The reference file shipped with the package (package data, ``mspsf/data/reference.toml``)."""
SLICE_IMAGE_HALF = 100.0
"""Half the lateral range (mm) of the stored laser-plane images."""
WIDTH_TALLIES = {"slice": "slice (paper's estimator)", "fluence_scattered": "scattered fluence"}


@dataclass(frozen=True)
class ValidationConfig:
    """What a validation run simulates and analyses. Lengths in mm, coefficients in 1/mm."""

    scatterings: tuple[float, ...] = (0.05, 0.1, 0.2, 0.4611)
    absorption: float = 0.0003
    g: float = 0.9
    length: float = 184.0
    photons: int = QUICK_PHOTONS
    batches: int = 8
    seed: int = 1
    max_angle: float | None = 5.0
    max_angle_sweep: tuple[float | None, ...] = (2.0, 10.0, None)
    sensitivity_fraction: float = 0.5
    """The wider tank's photons, a fraction of ``photons``."""
    cross_section_factor: float = 2.0
    check_distances: tuple[float, ...] = (60.0, 120.0, 180.0)
    profile_distance: float = 120.0
    dx: float = 4.0
    dz: float = 1.0
    dy: float = 4.0
    reference_photons: int = 400_000
    side_view_photons: int = 400_000
    volpath_spp: int = 16384
    fwhm_error_floor: float = 0.03

    def __post_init__(self) -> None:
        if not self.scatterings or any(not b > 0 for b in self.scatterings):
            raise ValueError(f"scatterings = {self.scatterings!r} is not valid; expected values > 0 1/mm")
        if self.batches < 3:
            raise ValueError(
                f"batches = {self.batches!r} is not valid; expected >= 3 (the jackknife and the references' "
                "permutation test)"
            )
        if self.photons < self.batches:
            raise ValueError(f"photons = {self.photons!r} is not valid; expected >= batches")
        if self.max_angle_sweep:
            check_filter_angles(frozenset({"slice_filters"}), self.max_angle_sweep)
        if not 0 < self.sensitivity_fraction <= 1:
            raise ValueError(f"sensitivity_fraction = {self.sensitivity_fraction!r}; valid range (0, 1]")
        for d in (*self.check_distances, self.profile_distance):
            if not 0 < d <= self.length:
                raise ValueError(f"distance {d!r} mm is outside the tank; valid range: (0, {self.length}] mm")

    def medium(self, b: float) -> Medium:
        return Medium(self.absorption, b, HenyeyGreenstein(self.g))

    def tank(self, b: float, cross_section_factor: float = 1.0) -> Tank:
        from mspsf.scene import DEFAULT_TANK_HEIGHT, DEFAULT_TANK_WIDTH

        return Tank(
            self.medium(b),
            length=self.length,
            width=DEFAULT_TANK_WIDTH * cross_section_factor,
            height=DEFAULT_TANK_HEIGHT * cross_section_factor,
        )

    def slab_options(self) -> va.SlabOptions:
        """The slab widths' and fits' settings: the s0/k model error floor, c_eff unweighted."""
        return va.SlabOptions(relative_error_floor=self.fwhm_error_floor, attenuation_weighted=False)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def _grid(config: ValidationConfig) -> Any:
    from mspsf.mc import TallyGrid

    return TallyGrid(dx=config.dx, dz=config.dz, dy=config.dy)


def main_run_spec(config: ValidationConfig, b: float) -> RunSpec:
    """The main run of one b: the checked quantities' tallies and ``slice_filters`` of ``max_angle_sweep``."""
    filters = ("slice_filters",) if config.max_angle_sweep else ()
    return RunSpec(
        config.tank(b),
        config.photons,
        config.batches,
        config.seed,
        ("slice", "fluence", "axis", "escape", "radial", *filters),
        config.max_angle,
        _grid(config),
        filter_angles=config.max_angle_sweep,
    )


def with_filter(main: xr.Dataset, angle: float | None) -> xr.Dataset:
    """The main run with its ``slice`` replaced by that of filter ``angle`` (degrees; None: none)."""
    label = NO_FILTER if angle is None else angle
    filtered = main.assign(slice=main["slice_filters"].sel(filter=label, drop=True))
    filtered.attrs["max_angle_deg"] = math.nan if angle is None else float(angle)
    return filtered


def _specs(config: ValidationConfig) -> dict[tuple[str, float, Any], RunSpec]:
    """Every run of the validation, keyed by (purpose, b, setting)."""
    grid = _grid(config)
    sensitivity = max(config.batches, round(config.photons * config.sensitivity_fraction))
    specs: dict[tuple[str, float, Any], RunSpec] = {}
    for b in config.scatterings:
        specs[("main", b, config.max_angle)] = main_run_spec(config, b)
        specs[("cross_section", b, config.cross_section_factor)] = RunSpec(
            config.tank(b, config.cross_section_factor),
            sensitivity,
            config.batches,
            config.seed + 2,
            ("slice", "fluence"),
            config.max_angle,
            grid,
        )
    specs.update(crosscheck_specs(config, grid))
    specs.update(side_view_specs(config))
    return specs


ANALYSIS_SECONDS_PER_B = 10.0
"""Estimated analysis time of one b, s, on the 2-core machine with a worker per core."""
VOLPATH_SECONDS_PER_SPP = 7.0e-4
"""Estimated volpath render time, s per sample per pixel."""


def job_estimate(config: ValidationConfig, store: Store, calibration_runs: int = 0) -> job_budget.JobEstimate:
    """The job's estimate: the batches and renders ``store`` lacks, the analysis, ``calibration_runs``."""
    seconds = (
        VOLPATH_SECONDS_PER_SPP
        * config.volpath_spp
        * uncached_volpath_renders(config, store)
        / VOLPATH_RENDERS
    )
    seconds += ANALYSIS_SECONDS_PER_B * len(config.scatterings) * (1 + calibration_runs)
    missing = 0
    for spec in _specs(config).values():
        absent = sum(not store.path("mc", spec.batch_key(i)).exists() for i in range(spec.batches))
        missing += absent
        if absent:
            seconds += job_budget.mc_seconds(spec.tank, absent * spec.photons_per_batch, spec.engine)
    for b in config.scatterings:
        main = main_run_spec(config, b)
        seconds += calibration_runs * job_budget.mc_seconds(main.tank, main.photons, main.engine)
    calibration = f", {calibration_runs} calibration runs" if calibration_runs else ""
    what = f"validate: {len(config.scatterings)} b values, {missing} Monte Carlo batches to run{calibration}"
    return job_budget.JobEstimate(what, seconds)


def simulate_all(
    config: ValidationConfig, store: Store, backend: str | None, progress: bool, client: Any = None
) -> dict:
    """Every run, keyed (purpose, b, setting), from ``store`` or simulated (on ``client``'s cluster first)."""
    specs = _specs(config)
    if client is not None:
        simulate_specs_on_cluster(client, list(specs.values()), store, backend, progress)
    total = sum(spec.batches for spec in specs.values())
    bar = tqdm(total=total, desc="Monte Carlo batches", unit="batch", disable=not progress, file=sys.stderr)
    counts = {"simulated": 0, "loaded": 0}

    def advance(dataset: xr.Dataset, cached: bool) -> None:
        counts["loaded" if cached else "simulated"] += 1
        bar.set_postfix_str(f"{counts['simulated']} simulated, {counts['loaded']} loaded", refresh=False)
        bar.update()

    try:
        with messages_above_bars():
            return {
                key: run_batches(spec, store, backend=backend, on_batch=advance)
                for key, spec in specs.items()
            }
    finally:
        bar.close()


def simulate_specs_on_cluster(
    client: Any, specs: list[RunSpec], store: Store, backend: str | None, progress: bool
) -> None:
    """:func:`mspsf.runs.mc_batches.simulate_on_cluster` with a progress bar over the batches sent."""
    description = "Monte Carlo batches on the cluster"
    with tqdm(desc=description, unit="batch", disable=not progress, file=sys.stderr) as bar:
        simulate_on_cluster(client, specs, store, backend, on_done=bar.update)


def _fwhm_distances(ds: xr.Dataset) -> np.ndarray:
    return va.default_distances(ds["x"].values)


def _stage(description: str, total: int, enabled: bool) -> tqdm:
    """A progress bar on stderr for one stage of the analysis."""
    return tqdm(total=total, desc=description, disable=not enabled, file=sys.stderr)


@dataclass(frozen=True)
class MainMeasurement:
    """What the main run of one b measures: the checked quantities and the fits behind them."""

    measured: dict[str, va.Estimate]
    widths: dict[str, xr.Dataset]
    fits: dict[str, Any]
    attenuation: Any
    radial: Any


def measure_main(config: ValidationConfig, b: float, main: xr.Dataset) -> MainMeasurement:
    """The checked quantities of one b from its main run, each with its jackknife interval."""
    distances = _fwhm_distances(main)
    options = config.slab_options()
    measured: dict[str, va.Estimate] = {}
    fits = {}
    widths = {}
    for variable in WIDTH_TALLIES:
        widths[variable] = va.widths_from_dataset(main, distances, variable=variable, statistics=("fwhm",))
        fits[variable] = va.shift_factor_from_dataset(main, distances, variable=variable, options=options)
        check = va.widths_from_dataset(
            main, list(config.check_distances), variable=variable, statistics=("fwhm",)
        )
        for name, estimate in va.width_quantities(check, scattering=b).items():
            measured[name.replace("fwhm[", f"fwhm_{variable}[")] = estimate
        for name, estimate in fits[variable].quantities().items():
            measured[name.replace("[", f"_{variable}[", 1)] = estimate
    attenuation = va.attenuation_from_dataset(
        main, fit_range=va.scene_fit_range(config.absorption + b, config.length), options=options
    )
    measured.update(attenuation.quantities())
    core = va.widths_from_dataset(
        main,
        list(config.check_distances),
        variable="fluence_scattered",
        statistics=("gaussian_sigma", "missed_fraction"),
    )
    measured.update(
        va.width_quantities(core, scattering=b, statistic="missed_fraction", name="missed_fraction")
    )
    radial = radial_results(main, config.medium(b), config.check_distances, distances)
    measured.update(radial.measured)
    return MainMeasurement(measured, widths, fits, attenuation, radial)


@dataclass(frozen=True)
class AnalysisOfB:
    """Everything the analysis draws from the runs of one b (:func:`analyse_b`)."""

    measured: dict[str, va.Estimate]
    sensitivity_rows: list[dict]
    radial_width_rows: list[dict]
    first_order_rows: list[dict]
    figure_data: xr.Dataset
    agreement: list[dict]
    engine_curves: xr.Dataset
    theory_rows: list[dict]
    theory_note: str


def analyse_b(config: ValidationConfig, b: float, runs: dict, store_root: str | None = None) -> AnalysisOfB:
    """One b's analysis from ``runs`` (keyed as :func:`simulate_all`'s); transport kept at ``store_root``."""
    main = runs[("main", b, config.max_angle)]
    distances = _fwhm_distances(main)
    options = config.slab_options()
    main_b = measure_main(config, b, main)
    fits, radial = main_b.fits, main_b.radial
    rows = []
    for angle in config.max_angle_sweep:
        fit = va.shift_factor_from_dataset(with_filter(main, angle), distances, options=options)
        rows.append(_sensitivity_row("max_angle [deg]", "none" if angle is None else f"{angle:g}", b, fit))
    main_angle = "none" if config.max_angle is None else f"{config.max_angle:g}"
    rows.append(_sensitivity_row("max_angle [deg]", main_angle, b, fits["slice"]))
    wide = runs[("cross_section", b, config.cross_section_factor)]
    for variable in WIDTH_TALLIES:
        fit = va.shift_factor_from_dataset(wide, distances, variable=variable, options=options)
        rows.append(
            _sensitivity_row(f"cross-section x{config.cross_section_factor:g} ({variable})", "", b, fit)
        )
    for variable, fit in radial.fits.items():
        rows.append(_sensitivity_row(f"radial core FWHM ({variable})", "", b, fit))
    figure_data = _per_b_dataset(config, b, main, main_b)
    agreement, curves = compare_engines(config, b, runs, figure_data["x"].values)
    ratio = main_b.measured.get(va.quantity_name("c_eff_over_c", b=b), va.Estimate.failed("not measured"))
    store = None if store_root is None else Store(store_root)
    theory, note = theory_rows(config, b, main, ratio, store)
    return AnalysisOfB(
        main_b.measured,
        rows,
        radial.width_rows,
        radial.first_order_rows,
        figure_data,
        agreement,
        curves,
        theory,
        note,
    )


@dataclass(frozen=True)
class ValidationAnalysis:
    """What the report is written from (:func:`analyse`)."""

    dataset: xr.Dataset
    """Everything the figures are drawn from (``analysis.nc``)."""
    measured: dict[str, va.Estimate]
    """The checked quantities."""
    tables: dict[str, list[dict]]
    """``"claims"``, ``"sensitivity"``, ``"radial_widths"``, ``"first_order"``, ``"runs"``."""
    agreement: list[dict]
    """The engine cross-check's rows and the volpath spot check's."""
    theories: dict[str, Any]
    """The theories' section (:func:`mspsf.runs.validation_theories.theory_section`)."""


def _run_rows(runs: dict) -> list[dict]:
    return [
        {
            "run": f"{purpose} b={b:g} setting={setting}",
            "photons": int(ds.attrs["photons"]),
            "batches": int(ds.attrs["batches"]),
            "seed": int(ds.attrs["seed"]),
            "seconds": float(ds.attrs["seconds"]),
            "events": int(ds["events"].sum()),
            "truncated photons": int(ds["truncated_photons"].sum()),
        }
        for (purpose, b, setting), ds in runs.items()
    ]


def analyse_every_b(
    config: ValidationConfig,
    runs: dict,
    store_root: str | None,
    pool: AnalysisPool,
    on_done: Callable[[int], Any] | None = None,
) -> list[AnalysisOfB]:
    """:func:`analyse_b` of every b of ``config``, on ``pool``'s workers, in the order of the b values."""
    calls = [
        (config, b, {key: run for key, run in runs.items() if key[1] == b}, store_root)
        for b in config.scatterings
    ]
    return pool.map(analyse_b, calls, on_done)


def analyse(
    config: ValidationConfig,
    runs: dict,
    backend: str | None = None,
    progress: bool = False,
    store: Store | None = None,
    pool: AnalysisPool | None = None,
) -> ValidationAnalysis:
    """Every b's :func:`analyse_b` on ``pool`` (default: here), then the claims, volpath and theories."""
    root = None if store is None else str(store.root)
    with _stage("fits and engine cross-check per b", len(config.scatterings), progress) as bar:
        per_b = analyse_every_b(config, runs, root, pool or AnalysisPool(1), on_done=lambda _: bar.update())
    measured = {name: e for piece in per_b for name, e in piece.measured.items()}
    sensitivity_rows = [row for piece in per_b for row in piece.sensitivity_rows]
    tables: dict[str, list[dict]] = {
        "sensitivity": sensitivity_rows,
        "radial_widths": [row for piece in per_b for row in piece.radial_width_rows],
        "first_order": [row for piece in per_b for row in piece.first_order_rows],
        "claims": claims_rows(config, runs, measured, sensitivity_rows),
        "runs": _run_rows(runs),
    }
    analysis = xr.concat(
        [piece.figure_data for piece in per_b],
        dim="b",
        combine_attrs="override",
        coords="minimal",
        compat="override",
    )
    slices = [
        runs[("main", b, config.max_angle)]["slice"].sel(z=slice(-SLICE_IMAGE_HALF, SLICE_IMAGE_HALF))
        for b in config.scatterings
    ]
    b_axis = xr.DataArray(list(config.scatterings), dims="b")
    image = xr.concat([s.mean("batch") for s in slices], dim=b_axis)
    error = xr.concat([s.std("batch", ddof=1) / np.sqrt(s.sizes["batch"]) for s in slices], dim=b_axis)
    for name, values in (("slice_image", image), ("slice_image_stderr", error)):
        images = values.rename({"x": "x_image", "z": "z_image"})
        analysis[name] = images.assign_attrs(units="1/mm^3 per photon")
    analysis.attrs.update(max_angle_deg="none" if config.max_angle is None else config.max_angle)
    agreement = [row for piece in per_b for row in piece.agreement]
    curves = xr.combine_by_coords([piece.engine_curves for piece in per_b])
    with _stage("volpath spot-check renders", VOLPATH_RENDERS, progress) as bar:
        views, volpath_row = side_view_analysis(config, runs, backend, on_render=bar.update, store=store)
    agreement.append(volpath_row)
    analysis = xr.merge([analysis, curves, views], combine_attrs="override")
    theories = section(
        [row for piece in per_b for row in piece.theory_rows], [piece.theory_note for piece in per_b]
    )
    return ValidationAnalysis(analysis, measured, tables, agreement, theories)


def _sensitivity_row(setting: str, value: str, b: float, fit: Any) -> dict:
    return {
        "setting": setting,
        "value": value,
        "b [1/mm]": b,
        "s0 [mfp]": fit.s0.value,
        "s0 low": fit.s0_interval.low,
        "s0 high": fit.s0_interval.high,
        "k": fit.k.value,
        "k low": fit.k_interval.low,
        "k high": fit.k_interval.high,
        "reason": _fit_reason(fit),
    }


def _fit_reason(fit: Any) -> str:
    """Why a fit's numbers mean little (its, its jackknife's reason, a k interval reaching 0); else ``""``."""
    reasons = [fit.reason, fit.s0_interval.reason, fit.k_interval.reason]
    k = fit.k_interval if fit.k_interval.has_interval else fit.k
    if fit.ok and k.has_interval and k.low <= 0:
        reasons.append(
            f"k's {k.level:.0%} interval [{k.low:.2g}, {k.high:.2g}] reaches 0: the FWHM does not fix k "
            f"(s0-k correlation {fit.correlation:.4f})"
        )
    return "; ".join(dict.fromkeys(r for r in reasons if r))


def _per_b_dataset(
    config: ValidationConfig, b: float, main: xr.Dataset, measurement: MainMeasurement
) -> xr.Dataset:
    """The figure data of one b on the common ``x`` (FWHM distances) and ``z`` coordinates."""
    medium = config.medium(b)
    widths, fits, attenuation = measurement.widths, measurement.fits, measurement.attenuation
    x = widths["slice"]["distance"].values
    mean = main.mean("batch")
    profiles, _ = va.cross_sections(
        mean["fluence_scattered"].values, mean["x"].values, mean["z"].values, [config.profile_distance]
    )
    axis = mean["axis"].values
    axis_x = mean["x"].values
    normalised = axis / axis[0] if axis[0] > 0 else axis * np.nan
    onset = config.profile_distance - 8.0 / b
    profile_w = math.sqrt(float(model.spread_variance(onset, medium))) if onset > 0 else math.nan
    data = {
        "fwhm": ("x", widths["slice"]["fwhm"].values),
        "fwhm_low": ("x", widths["slice"]["fwhm_low"].values),
        "fwhm_high": ("x", widths["slice"]["fwhm_high"].values),
        "fwhm_scattered": ("x", widths["fluence_scattered"]["fwhm"].values),
        "fwhm_scattered_low": ("x", widths["fluence_scattered"]["fwhm_low"].values),
        "fwhm_scattered_high": ("x", widths["fluence_scattered"]["fwhm_high"].values),
        "model_fwhm_shifted": ("x", model.spread_fwhm(x, medium)),
        "model_fwhm_unshifted": ("x", model.spread_fwhm(x, medium, shift=0.0)),
        "axis": ("axis_x", normalised),
        "profile": ("z", profiles[0]),
        "profile_distance": config.profile_distance,
        "profile_model_sigma": profile_w,
        "extinction": medium.extinction,
        "c_eff": attenuation.c_eff.value,
        "s0": fits["slice"].s0.value,
        "k": fits["slice"].k.value,
    }
    ds = xr.Dataset(data, coords={"x": x, "axis_x": axis_x, "z": mean["z"].values})
    convergence = radial_convergence(main, list(config.check_distances))
    curves = measurement.radial.curves.assign_coords(x=x)
    ds = xr.merge([ds, curves, convergence], combine_attrs="override")
    return ds.expand_dims(b=[b])
