"""`mspsf validate --update-reference`: the validation run, then a new reference file from it.

Runs as :func:`mspsf.runs.validate_job.run_validation`, with the calibration runs before the check: the
entries (:mod:`mspsf.validate.reference_making`) are written, then the run is checked against them.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import os
import sys
from pathlib import Path

from tqdm import tqdm

from mspsf import cli_checks
from mspsf import validate as va
from mspsf.runs.analysis_pool import AnalysisPool
from mspsf.runs.interval_coverage import seed_measurements
from mspsf.runs.validate_job import (
    CALIBRATION_RUNS,
    NO_CHECK_CONFLICT,
    checked_inputs,
    config_from_args,
    run_validation,
)
from mspsf.runs.validation import QUICK_PHOTONS, REFERENCE_FILE, REFERENCE_PHOTONS, ValidationConfig
from mspsf.store import Store
from mspsf.validate.reference_making import (
    calibration_failures,
    calibration_warnings,
    reference_entries_from_measured,
    write_reference_file,
)
from mspsf.version import code_version

__all__ = [
    "CALIBRATION_SEED",
    "calibration_runs",
    "false_alarm_lines",
    "main_update_reference",
    "reference_entries",
]

CALIBRATION_SEED = 2000
"""The first calibration run's seed (main runs only; the job's own runs use seed to seed + 5)."""


def _check_photons(config: ValidationConfig) -> int:
    """The photon count the reference file is made to check: the quick default, or less."""
    return min(QUICK_PHOTONS, config.photons)


def calibration_runs(
    config: ValidationConfig,
    runs: int,
    store: Store,
    backend: str | None,
    progress: bool,
    pool: AnalysisPool | None = None,
) -> list[dict[str, va.Estimate]]:
    """The checked quantities of ``runs`` independent main runs at the check's photon count (seeds
    :data:`CALIBRATION_SEED` and up), cached in ``store``, measured on ``pool`` (default: here)."""
    check = dataclasses.replace(config, photons=_check_photons(config))
    seeds = range(CALIBRATION_SEED, CALIBRATION_SEED + runs)
    bars = {
        stage: tqdm(total=runs, desc=f"calibration runs {stage}", disable=not progress, file=sys.stderr)
        for stage in ("simulated", "measured")
    }
    try:
        measured = seed_measurements(
            check, seeds, store, backend, on_seed=lambda stage, _: bars[stage].update(), pool=pool
        )
    finally:
        for bar in bars.values():
            bar.close()
    return list(measured.values())


def reference_entries(
    measured: dict[str, va.Estimate],
    config: ValidationConfig,
    run_id: str,
    calibration: list[dict[str, va.Estimate]] = (),
) -> dict[str, va.ReferenceEntry]:
    """Reference entries from this run's values and standard errors; informational, with the reason,
    where there is no value, the check's photons would not resolve it, or ``calibration`` distrusts it."""
    source = va.Source(run_id, config.photons, dt.date.today().isoformat(), code_version())
    return reference_entries_from_measured(
        measured,
        source=source,
        dof=config.batches - 1,
        check_photons=_check_photons(config),
        calibration=calibration,
    )


def false_alarm_lines(
    references: dict[str, va.ReferenceEntry],
    calibration: list[dict[str, va.Estimate]],
    config: ValidationConfig,
) -> list[str]:
    """The new file's false alarms on its calibration runs: a count, the failing runs, the warnings."""
    if not calibration:
        return []
    failures = calibration_failures(
        references, calibration, run_dof=config.batches - 1, photons=_check_photons(config)
    )
    lines = [
        f"false alarms of the new reference file: {sum(bool(f) for f in failures)} of {len(failures)} "
        f"calibration runs at {_check_photons(config):.2g} photons fail the check"
    ]
    for seed, failed in zip(range(CALIBRATION_SEED, CALIBRATION_SEED + len(failures)), failures, strict=True):
        if failed:
            lines.append(f"  seed {seed}: {', '.join(failed)}")
    warnings = calibration_warnings(references, calibration, dof=config.batches - 1)
    return lines + [f"calibration warning: {line}" for line in warnings]


def _reference_target(args: argparse.Namespace, config: ValidationConfig) -> Path:
    """Where ``--update-reference`` writes: ``--reference``, else the package's file if it is writable."""
    if args.reference is not None:
        target = Path(args.reference)
    elif isinstance(REFERENCE_FILE, Path) and os.access(REFERENCE_FILE, os.W_OK):
        target = REFERENCE_FILE
    else:
        raise ValueError(
            f"--update-reference: the package's reference file {REFERENCE_FILE} is not writable; "
            "give --reference PATH to write the new references to"
        )
    target = cli_checks.writable_file(target, "--reference")
    print(f"mspsf: --update-reference rewrites {target} when the run ends", file=sys.stderr)
    if config.photons < REFERENCE_PHOTONS:
        print(
            f"mspsf: warning: --update-reference from {config.photons:.1e} photons per b, fewer than the "
            f"reference's {REFERENCE_PHOTONS:.0e}: the new references carry that run's noise",
            file=sys.stderr,
        )
    return target


def main_update_reference(args: argparse.Namespace) -> int:
    """Run ``mspsf validate --update-reference``: 0 if the run passes the new file's check, else 1; every
    input is checked before any work."""
    if args.no_check:
        raise ValueError(NO_CHECK_CONFLICT)
    runs = CALIBRATION_RUNS if args.calibration_runs is None else args.calibration_runs
    if runs == 1 or not 0 <= runs <= 100:
        raise ValueError(f"--calibration-runs = {runs} is not valid; valid: 0 or 2-100")
    config = config_from_args(args)
    inputs = checked_inputs(args)
    target = _reference_target(args, config)

    def make_references(
        measured: dict[str, va.Estimate], run_id: str, store: Store, pool: AnalysisPool
    ) -> tuple[dict[str, va.ReferenceEntry], str]:
        calibration = calibration_runs(config, runs, store, args.backend, not args.quiet, pool)
        references = reference_entries(measured, config, run_id, calibration)
        write_reference_file(target, references)
        lines = [
            f"Reference values written to {target} from this run.",
            *false_alarm_lines(references, calibration, config),
        ]
        return references, "\n".join(lines)

    return run_validation(args, config, inputs, make_references, calibration_runs=runs)
