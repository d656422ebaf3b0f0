"""Do the 95 % intervals cover 95 %? The validation's quantities over independent seeds.

An interval covers when it holds the all-seeds mean; coverage per family with a Clopper-Pearson 95 %
interval. ``studies/interval_coverage.py`` prints docs/validation.md's table.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable
from typing import Any, NamedTuple

import numpy as np
from scipy import stats

from mspsf.runs.analysis_pool import AnalysisPool
from mspsf.runs.mc_batches import run_batches, simulate_on_cluster
from mspsf.runs.validation import ValidationConfig, main_run_spec, measure_main
from mspsf.store import Store
from mspsf.validate import Estimate
from mspsf.validate.reference_file import base_name

__all__ = [
    "FAMILIES",
    "QuantityCoverage",
    "coverage_rows",
    "family",
    "quantity_coverage",
    "seed_measurements",
]

FAMILIES = {
    "widths": ("fwhm", "rms_radius", "r50", "r90"),
    "s0": ("s0",),
    "k": ("k",),
    "c_eff": ("c_eff",),
    "missed fraction": ("missed_fraction",),
}
"""Quantity families of the coverage table, by the first word(s) of the base name."""


def family(name: str) -> str:
    """The family of a quantity (``"k_radial_slice[b=0.2]"`` -> ``"k"``); ValueError for none.

    >>> family("fwhm_core_radial_slice[b=0.2,x=60]"), family("c_eff_over_c[b=0.2]")
    ('widths', 'c_eff')
    """
    base = base_name(name)
    for label, prefixes in FAMILIES.items():
        if any(base == p or base.startswith(f"{p}_") for p in prefixes):
            return label
    raise ValueError(f"quantity {name!r} belongs to no family of {list(FAMILIES)}")


def _measured_from_store(config: ValidationConfig, b: float, root: str) -> dict[str, Estimate]:
    """The checked quantities of one stored main run (a worker's piece: it reads, never simulates)."""
    main = Store(root).load("mc_run", main_run_spec(config, b).run_key())
    if main is None:
        raise RuntimeError(
            f"the main run of b = {b:g} /mm, seed {config.seed}, is not in the store at {root}"
        )
    return measure_main(config, b, main).measured


def seed_measurements(
    config: ValidationConfig,
    seeds: Iterable[int],
    store: Store,
    backend: str | None = None,
    on_seed: Callable[[str, int], Any] | None = None,
    pool: AnalysisPool | None = None,
) -> dict[int, dict[str, Estimate]]:
    """The checked quantities of every b's main run per seed (Monte Carlo cached in ``store``, measured on
    ``pool``); ``on_seed(stage, seed)`` once a seed's runs are all ``"simulated"``, then ``"measured"``."""
    pool = pool or AnalysisPool(1)
    seeded = [dataclasses.replace(config, seed=seed) for seed in dict.fromkeys(int(s) for s in seeds)]
    specs = {run.seed: [main_run_spec(run, b) for b in run.scatterings] for run in seeded}
    if pool.client is not None:  # every seed's batches at once: the cluster's workers share them out
        simulate_on_cluster(pool.client, [spec for run in specs.values() for spec in run], store, backend)
    for run in seeded:
        for spec in specs[run.seed]:
            if not store.has("mc_run", spec.run_key()):
                run_batches(spec, store, backend=backend)
        if on_seed is not None:
            on_seed("simulated", run.seed)
    calls = [(run, b, str(store.root)) for run in seeded for b in run.scatterings]
    left = {run.seed: len(run.scatterings) for run in seeded}

    def done(index: int) -> None:
        seed = calls[index][0].seed
        left[seed] -= 1
        if not left[seed] and on_seed is not None:
            on_seed("measured", seed)

    pieces = pool.map(_measured_from_store, calls, on_done=done)
    out: dict[int, dict[str, Estimate]] = {run.seed: {} for run in seeded}
    for (run, _, _), measured in zip(calls, pieces, strict=True):
        out[run.seed].update(measured)
    return out


def _share_interval(covered: int, cases: int) -> tuple[float, float]:
    """Clopper-Pearson 95 % interval of a binomial share."""
    if cases == 0:
        return math.nan, math.nan
    ci = stats.binomtest(covered, cases).proportion_ci(0.95, method="exact")
    return float(ci.low), float(ci.high)


class QuantityCoverage(NamedTuple):
    """How one quantity's intervals did over the seeds."""

    covered: int
    """Intervals holding the all-seeds mean."""
    cases: int
    """Seeds whose estimate has an interval."""
    ratio: float
    """Scatter of the values over the seeds / their median standard error (NaN if that is 0)."""

    @property
    def share(self) -> float:
        return self.covered / self.cases


def quantity_coverage(measurements: dict[int, dict[str, Estimate]]) -> dict[str, QuantityCoverage]:
    """Per quantity finite in every seed: its coverage of the all-seeds mean, scatter vs stderr.

    >>> m = {s: {"k[b=1]": Estimate(v, v - 0.5, v + 0.5, stderr=0.25)} for s, v in enumerate([1.0, 1.2, 0.9])}
    >>> quantity_coverage(m)["k[b=1]"].share
    1.0
    """
    seeds = list(measurements)
    out = {}
    for name in dict.fromkeys(n for s in seeds for n in measurements[s]):
        estimates = [measurements[s].get(name, Estimate.failed("not measured")) for s in seeds]
        values = np.array([e.value for e in estimates])
        with_interval = [e for e in estimates if e.ok and e.has_interval]
        if len(with_interval) < 2 or not np.isfinite(values).all():
            continue
        target = float(values.mean())
        covered = sum(e.low <= target <= e.high for e in with_interval)
        stderr = float(np.median([e.stderr for e in with_interval]))
        ratio = float(values.std(ddof=1) / stderr) if stderr > 0 else math.nan
        out[name] = QuantityCoverage(covered, len(with_interval), ratio)
    return out


def coverage_rows(measurements: dict[int, dict[str, Estimate]]) -> list[dict[str, Any]]:
    """One row per family of :func:`quantity_coverage`: cases, covered share (95 %), median scatter / stderr.

    >>> m = {s: {"k[b=1]": Estimate(v, v - 0.5, v + 0.5, stderr=0.25)} for s, v in enumerate([1.0, 1.2, 0.9])}
    >>> row = coverage_rows(m)[0]
    >>> row["family"], row["cases"], row["covered"]
    ('k', 3, 3)
    """
    seeds = list(measurements)
    tally: dict[str, dict[str, Any]] = {}
    for name, result in quantity_coverage(measurements).items():
        row = tally.setdefault(family(name), {"quantities": 0, "cases": 0, "covered": 0, "ratios": []})
        row["quantities"] += 1
        row["cases"] += result.cases
        row["covered"] += result.covered
        if math.isfinite(result.ratio):
            row["ratios"].append(result.ratio)
    rows = []
    for label in FAMILIES:
        if label not in tally:
            continue
        row = tally[label]
        low, high = _share_interval(row["covered"], row["cases"])
        rows.append(
            {
                "family": label,
                "quantities": row["quantities"],
                "seeds": len(seeds),
                "cases": row["cases"],
                "covered": row["covered"],
                "coverage": row["covered"] / row["cases"],
                "coverage low": low,
                "coverage high": high,
                "scatter / stderr (median)": float(np.median(row["ratios"])) if row["ratios"] else math.nan,
            }
        )
    return rows
