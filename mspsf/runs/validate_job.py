"""`mspsf validate`: run the validation, check it against the reference run, write the report.

Checked against ``mspsf/data/reference.toml`` by :mod:`mspsf.validate.regression`, exit code per
:data:`PASS_MEANING`; the paper's claims are reported, never checked. See docs/validation.md.
"""

from __future__ import annotations

import argparse
import datetime as dt
import importlib.resources
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mspsf import cli_checks, job_budget
from mspsf import validate as va
from mspsf.model.paper_values import PAPER_VALUES
from mspsf.runs.analysis_pool import AnalysisPool, default_workers
from mspsf.runs.claims import compact_rows
from mspsf.runs.run_folders import claim_run_folder
from mspsf.runs.validation import (
    QUICK_PHOTONS,
    REFERENCE_FILE,
    ValidationAnalysis,
    ValidationConfig,
    analyse,
    job_estimate,
    simulate_all,
)
from mspsf.store import Store, content_key
from mspsf.validate.reference_file import predicted_unresolved
from mspsf.version import code_version


def add_validate_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mspsf validate``."""
    parser.add_argument("--photons", "-n", type=float, default=QUICK_PHOTONS, help="photons per b (e.g. 3e7)")
    parser.add_argument(
        "--batches", type=int, default=8, help="independent seed batches per run (3 to 1000; default 8)"
    )
    parser.add_argument(
        "--reference-photons",
        type=float,
        default=ValidationConfig.reference_photons,
        help="photons per b for the side-by-side run of both Monte Carlo engines",
    )
    parser.add_argument("--seed", type=int, default=1, help="base random seed")
    parser.add_argument(
        "--side-view-photons",
        type=float,
        default=ValidationConfig.side_view_photons,
        help="photons per b for the Fig. 1 side views",
    )
    parser.add_argument(
        "--volpath-spp", type=int, default=ValidationConfig.volpath_spp, help="spp of the volpath spot check"
    )
    parser.add_argument("--scatterings", "-b", type=float, nargs="+", default=None, help="b values, 1/mm")
    parser.add_argument("--max-angle", type=float, default=5.0, help="slice direction filter, deg (0: none)")
    parser.add_argument("--store", default=None, help="result cache folder (default $MSPSF_STORE or ./store)")
    parser.add_argument("--reports", default="reports", help="folder for reports/<run-id>/")
    parser.add_argument(
        "--reference",
        "--tolerances",  # its name until 2026-12: old commands still work
        dest="reference",
        default=None,
        help="reference file (TOML: values with standard errors); default: the one shipped with the package "
        "(mspsf/data/reference.toml)",
    )
    parser.add_argument(
        "--no-check", action="store_true", help="run and report without the regression check (no reference)"
    )
    parser.add_argument(
        "--update-reference",
        action="store_true",
        help="rewrite the reference file (--reference, else the package's) from this run's values",
    )
    parser.add_argument(
        "--calibration-runs",
        type=int,
        default=None,
        help="with --update-reference: independent runs at the quick default's photon count whose "
        f"scatter decides which entries are informational (0: none, else 2-100; default {CALIBRATION_RUNS})",
    )
    parser.add_argument("--backend", choices=["llvm", "cuda"], default=None)
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help=f"processes for the analysis, one b each at a time (default: this machine's cores, "
        f"{default_workers()}; 1: in this process)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        help="run the Monte Carlo batches and the analysis on an existing Dask scheduler (tcp://HOST:PORT; "
        "its workers, started with one thread each (dask worker --nthreads 1), must reach --store at the "
        "same path), as mspsf sweep does",
    )
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    job_budget.add_yes_argument(parser)


def config_from_args(args: argparse.Namespace) -> ValidationConfig:
    """The run's configuration; ValueError naming the option for any value out of range."""
    batches = cli_checks.count(args.batches, "--batches", low=3, high=1000)
    kwargs: dict[str, Any] = {
        "photons": cli_checks.count(args.photons, "--photons", low=batches),
        "batches": batches,
        "reference_photons": cli_checks.count(args.reference_photons, "--reference-photons", low=batches),
        "side_view_photons": cli_checks.count(args.side_view_photons, "--side-view-photons", low=batches),
        "volpath_spp": cli_checks.count(args.volpath_spp, "--volpath-spp", high=2**24),
        "seed": cli_checks.seed(args.seed),
        "max_angle": cli_checks.max_angle(args.max_angle),
    }
    if args.scatterings and not all(math.isfinite(b) and b > 0 for b in args.scatterings):
        raise ValueError(f"--scatterings = {args.scatterings!r} is not valid; valid: values > 0 1/mm")
    if args.scatterings:
        kwargs["scatterings"] = tuple(args.scatterings)
    return ValidationConfig(**kwargs)


CALIBRATION_RUNS = 20
"""Default ``--calibration-runs``: quick-default runs whose scatter picks the informational entries."""
NO_CHECK_CONFLICT = "--no-check does not go with --reference or --update-reference; give one of them"
REGRESSION_SECTION = "The regression check: this run against the reference run"
"""Title of the report section with the regression check (printed to the terminal too)."""
PASS_MEANING = (
    "A pass means this run is the same as the reference run within both runs' statistics: every "
    "resolved quantity within t* combined standard errors of its reference (Student t, Bonferroni over "
    "the entries, 5 % family-wise), no quantity unresolved, NaN, missing or unreferenced unless the "
    "reference file marks it informational, and the two Monte Carlo references and the volpath spot "
    "check in agreement. It says nothing about the paper: its claims are judged in their own table."
)


def _paper_value(name: str) -> float | None:
    base = name.split("[", 1)[0]
    for key, value in PAPER_VALUES.items():
        if base == key or base.startswith(f"{key}_"):
            return value
    return None


def _disagreement(row: dict[str, Any]) -> str:
    """One line naming a tally on which the two Monte Carlo references disagree."""
    detail = row["note"] or (
        f"max |z| {row['max |z|']:.3g} (bound {row['bound']:.3g}), permutation p {row['permutation p']:.3g}"
    )
    where = f"{row['tally']} at b = {row['b [1/mm]']:g} /mm"
    return f"DISAGREEMENT of the two Monte Carlo references: {where}: {detail}"


CLAIMS_TEXT = (
    "The default estimator's measurement of each claim with its 95 % interval: consistent when the "
    "paper's value lies inside it, inconsistent when not, unresolved when the run has no value or "
    "interval or when its half-width exceeds 10 % of the paper's value. Findings about the paper, not "
    "failures of this run (the exit code is about regressions)."
)
"""What the first table says (under its title)."""
EVERY_CLAIM_TEXT = (
    "Every claim row: the default estimator first, then the choices a reader could make (estimator, "
    "direction filter, fit range), so that the table shows how the verdict moves; with the reason "
    "where a claim is unresolved and the definition of each measurement."
)


def claims_sections(claims: list[dict]) -> list[dict[str, Any]]:
    """The report's two claim sections from :func:`~mspsf.runs.claims.claims_rows`: compact, every row."""
    compact = compact_rows(claims)
    columns = ["claim", "b [1/mm]", "paper", "measured", "verdict"]
    every = list(dict.fromkeys(key for row in claims for key in row))
    return [
        {"title": "The paper's claims judged", "text": CLAIMS_TEXT, "columns": columns, "rows": compact},
        {
            "title": "Every claim row: the alternative estimators, filters and fit ranges",
            "text": EVERY_CLAIM_TEXT,
            "columns": every,
            "rows": claims,
        },
    ]


def verdict_counts(checks: list[va.CheckResult], failures: list[str]) -> str:
    """The report's verdict line: PASS or FAIL and the counts behind it."""
    checked = [c for c in checks if c.status != "informational"]
    failed = sum(not c.passed for c in checks)
    counts = (
        f"{len(checked) - failed} of {len(checked)} checked quantities as the reference run"
        if checks
        else "not checked (--no-check)"
    )
    others = len(failures) - failed
    if others:
        counts += f", {others} disagreement{'s' if others > 1 else ''} of the Monte Carlo references"
    return f"{'PASS' if not failures else 'FAIL'}: {counts}"


def _summary(
    config: ValidationConfig,
    run_id: str,
    analysis: ValidationAnalysis,
    checks: list[va.CheckResult],
    references: dict[str, va.ReferenceEntry],
    reference_note: str,
) -> dict[str, Any]:
    """``summary.json``: the verdict, the quantities, and the report's sections in order."""
    measured, tables, agreement = analysis.measured, analysis.tables, analysis.agreement
    rows = [
        {
            "quantity": result.name,
            "value": result.measured.value,
            "low": result.measured.low,
            "high": result.measured.high,
            "paper": _paper_value(result.name),
            "reference": result.reference,
            "reference stderr": None if result.source is None else references[result.name].stderr,
            "allowed": result.allowed,
            "score": result.score,
            "status": result.status,
            "note": result.informational or result.measured.reason,
        }
        for result in checks
    ]
    if not checks:
        rows = [
            {"quantity": name, "value": e.value, "low": e.low, "high": e.high, "paper": _paper_value(name)}
            for name, e in measured.items()
        ]
    failures = [c.message for c in checks if not c.passed]
    failures += [_disagreement(row) for row in agreement if not row["agree"]]
    return {
        "run_id": run_id,
        "code_version": code_version(),
        "created": dt.datetime.now().isoformat(timespec="seconds"),
        "config": config.to_dict(),
        "passed": not failures,
        "verdict": verdict_counts(checks, failures),
        "pass_meaning": PASS_MEANING,
        "failures": failures,
        "quantities": {name: estimate.to_dict() for name, estimate in measured.items()},
        "claims": tables["claims"],
        "sections": [
            *claims_sections(tables["claims"]),
            {
                "title": REGRESSION_SECTION,
                "text": (
                    f"{PASS_MEANING} s0 in mean free paths, k dimensionless, c_eff in 1/mm, widths in mm at "
                    "x mm; intervals are 95 % intervals over the seed batches (delete-one jackknife, Student "
                    "t); 'allowed' is the largest |value - reference| that passes, 'score' the deviation in "
                    f"combined standard errors. {reference_note}"
                ),
                "columns": list(rows[0]) if rows else [],
                "rows": rows,
            },
            {
                "title": "Widths of the radial estimators (the default)",
                "text": (
                    "Radial tallies around the beam axis (collision score), first collisions left out: "
                    "fwhm_core is the FWHM of a smooth core fitted to the profile (well conditioned by "
                    "construction), rms_radius the second-moment radius, r50 and r90 the encircled-power "
                    "radii within the tally's radius; the last column says whether the model-free half "
                    "maximum (monotone fit of the data) is well conditioned."
                ),
                "columns": list(tables["radial_widths"][0]) if tables["radial_widths"] else [],
                "rows": tables["radial_widths"],
            },
            {
                "title": "The first order in or out",
                "text": (
                    "The paper's profiles contain every event, the first collisions (all on the axis line) "
                    "included. The naive half-maximum FWHM of the radial slice moves with them; the core "
                    "FWHM, fitted outside the innermost bins, does not."
                ),
                "columns": list(tables["first_order"][0]) if tables["first_order"] else [],
                "rows": tables["first_order"],
            },
            {
                "title": "Sensitivity of s0 and k to the estimator, the filter and the cross-section",
                "text": (
                    "Fits of the slab slice FWHM (unless stated): other max_angle filters (scored from the "
                    "main run's photons, so their differences from the main filter are paired), a wider tank "
                    f"({config.sensitivity_fraction:g} of the photons, its own seed)"
                ),
                "columns": list(tables["sensitivity"][0]) if tables["sensitivity"] else [],
                "rows": tables["sensitivity"],
            },
            {
                "title": "The two Monte Carlo references: custom engine vs Mitsuba 3 light tracer",
                "text": (
                    f"Both engines, {config.reference_photons:.0e} photons per b each in {config.batches} "
                    "seed batches, compared bin by bin over the bins with counts in every batch: max |z| "
                    "against a Bonferroni bound and a permutation test of the chi-square, both at 99.9 %. "
                    "The last row, the volpath spot check, is Welch's test on the strip's total (every "
                    "pixel, none selected) of the volpath renders against the tracer's batches at 99.9 %, "
                    "with the ratio and its 95 % interval: its chi2/dof is that test's z^2 and it has no "
                    "permutation p. The FWHM curves of both engines are in the figure 'references'."
                ),
                "columns": list(agreement[0]) if agreement else [],
                "rows": agreement,
            },
            analysis.theories,
            {
                "title": "Scene, photons, seeds and times",
                "text": json.dumps(config.to_dict()),
                "columns": list(tables["runs"][0]) if tables["runs"] else [],
                "rows": tables["runs"],
            },
        ],
    }


def _print_table(summary: dict[str, Any]) -> None:
    """The regression check's rows that fail the job (all rows in the report)."""
    (section,) = [s for s in summary["sections"] if s["title"] == REGRESSION_SECTION]
    rows = [row for row in section["rows"] if row.get("status") in va.FAILING]
    if not rows:
        return
    print(f"{'quantity':<40}{'value':>11}{'95% interval':>24}{'paper':>9}{'score':>8}  check")
    for row in rows:
        interval = f"[{row['low']:.4g}, {row['high']:.4g}]" if math.isfinite(row["low"]) else ""
        paper = "" if row["paper"] is None else f"{row['paper']:.3g}"
        score = row.get("score", math.nan)
        shown = f"{score:+.2f}" if math.isfinite(score) else ""
        status = row.get("status", "")
        status = status.upper() if status in va.FAILING else status
        print(f"{row['quantity']:<40}{row['value']:>11.4g}{interval:>24}{paper:>9}{shown:>8}  {status}")


def verdict_line(summary: dict[str, Any], report: Path) -> str:
    """The run's verdict in one line: PASS or FAIL, the counts behind it, the report's path and the time."""
    return f"{summary['verdict']}; report: {report} ({summary['seconds']:.0f} s)"


def _say_unresolved(references: dict[str, va.ReferenceEntry], photons: int) -> None:
    """Warn of the entries predicted unresolved at ``photons`` per b, and of the photons that resolve them."""
    unresolved = predicted_unresolved(references, photons)
    if not unresolved:
        return
    names = sorted(unresolved, key=unresolved.get, reverse=True)
    shown = ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")
    print(
        f"mspsf: warning: at {photons:.3g} photons per b, {len(names)} checked quantities are predicted "
        f"unresolved and will fail the check ({shown}); --photons {max(unresolved.values()):.2g} or more "
        "resolves them",
        file=sys.stderr,
    )


def _b_label(name: str) -> str | None:
    """The ``b=...`` label of a quantity name (``"s0_slice[b=0.2]"`` -> ``"0.2"``), None without one."""
    labels = name.partition("[")[2].rstrip("]").split(",")
    return next((label[2:] for label in labels if label.startswith("b=")), None)


def _load_references(
    args: argparse.Namespace, config: ValidationConfig
) -> tuple[str, dict[str, va.ReferenceEntry]]:
    """The reference file's name and its entries for this run's b values, before any work; ValueError
    naming the file when it is missing or malformed or lacks a b of the run."""
    with importlib.resources.as_file(REFERENCE_FILE) as default:
        path = default if args.reference is None else cli_checks.readable_file(args.reference, "--reference")
        try:
            entries = va.load_reference_file(path)
        except ValueError as error:  # tomllib's syntax errors name no file
            message = str(error)
            raise ValueError(message if str(path) in message else f"--reference {path}: {message}") from None
    run_b = {f"{b:g}" for b in config.scatterings}
    referenced = {_b_label(name) for name in entries}
    unreferenced = sorted(run_b - referenced, key=float)
    if unreferenced:
        known = ", ".join(sorted((b for b in referenced if b is not None), key=float)) or "none"
        message = f"{path} has no reference values for b = {', '.join(unreferenced)} (it has b = {known})"
        raise ValueError(
            f"--scatterings {' '.join(unreferenced)}: {message}; their quantities could not be checked: give "
            "--no-check to run unchecked, or --update-reference --reference NEW.toml to make references"
        )
    chosen = {name: t for name, t in entries.items() if _b_label(name) in run_b | {None}}
    return str(path), chosen


ReferenceStep = Callable[
    [dict[str, va.Estimate], str, Store, AnalysisPool], tuple[dict[str, va.ReferenceEntry] | None, str]
]
"""``(measured, run_id, store, pool) -> (references, note)`` before the check (references None: no check)."""


@dataclass(frozen=True)
class JobInputs:
    """The job's checked inputs: its worker processes, its store and its reports folder."""

    workers: int
    store: Store
    reports: Path


def checked_inputs(args: argparse.Namespace) -> JobInputs:
    """``--workers``/``--scheduler``, ``--store``, ``--reports`` checked before any work; ValueError."""
    workers = (
        default_workers() if args.workers is None else cli_checks.count(args.workers, "--workers", high=256)
    )
    if args.scheduler is not None:
        if args.workers is not None:
            raise ValueError("give --workers (processes here) or --scheduler (a Dask cluster), not both")
        cli_checks.scheduler(args.scheduler)
    store = Store(cli_checks.store_folder(args.store))
    return JobInputs(workers, store, cli_checks.writable_folder(args.reports, "--reports"))


def main_validate(args: argparse.Namespace) -> int:
    """Run ``mspsf validate`` (``--update-reference`` is :mod:`mspsf.runs.reference_update`'s):
    0 on a pass (:data:`PASS_MEANING`), else 1; every input is checked before any work."""
    if args.update_reference:
        raise ValueError(
            "--update-reference is its own job: mspsf.runs.reference_update.main_update_reference "
            "(the mspsf command sends it there)"
        )
    if args.no_check and args.reference is not None:
        raise ValueError(NO_CHECK_CONFLICT)
    if args.calibration_runs is not None:
        raise ValueError("--calibration-runs goes with --update-reference only")
    config = config_from_args(args)
    inputs = checked_inputs(args)
    if args.no_check:
        unchecked = "Not checked against reference values (--no-check)."
        return run_validation(args, config, inputs, lambda *_: (None, unchecked))
    reference_name, references = _load_references(args, config)
    _say_unresolved(references, config.photons)
    note = f"References from {reference_name} ({len(references)} quantities for the b values of this run)."
    return run_validation(args, config, inputs, lambda *_: (references, note))


def run_validation(
    args: argparse.Namespace,
    config: ValidationConfig,
    inputs: JobInputs,
    references: ReferenceStep,
    calibration_runs: int = 0,
) -> int:
    """The job on checked ``inputs``: Monte Carlo, analysis, ``references`` (which may run the
    ``calibration_runs``, counted in the estimate), check, report and verdict line; 0 on a pass."""
    from mspsf.reports.html import write_report

    store = inputs.store
    run_dir = claim_run_folder(inputs.reports, content_key(config.to_dict())[:8])
    job_budget.announce(job_estimate(config, store, calibration_runs), go_on=args.yes)
    start = time.perf_counter()
    progress = not args.quiet
    with AnalysisPool(inputs.workers, args.scheduler) as pool:  # workers start while the Monte Carlo runs
        runs = simulate_all(config, store, args.backend, progress=progress, client=pool.client)
        result = analyse(config, runs, args.backend, progress=progress, store=store, pool=pool)
        entries, note = references(result.measured, run_dir.name, store, pool)
        checks = (
            []
            if entries is None
            else va.check(result.measured, entries, run_dof=config.batches - 1, photons=config.photons)
        )
        summary = _summary(config, run_dir.name, result, checks, entries or {}, note)
        summary["seconds"] = time.perf_counter() - start
        result.dataset.to_netcdf(run_dir / "analysis.nc", engine="h5netcdf")
        report = write_report(run_dir, summary, result.dataset, progress=progress, map_pieces=pool.map)
    _print_table(summary)
    for message in summary["failures"]:
        print(message, file=sys.stderr)
    print(note)
    print(verdict_line(summary, report))
    return 0 if summary["passed"] else 1
