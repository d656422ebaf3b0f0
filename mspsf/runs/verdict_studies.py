"""Running `mspsf validate` many times: for the false-alarm rate and the detection power.

``studies/false_alarms.py`` runs the unperturbed job at seeds that played no part in choosing the
rule; ``studies/detection_power.py`` and ``tests/runs/test_detection_power.py`` run it under the
perturbations of :mod:`mspsf.runs.perturbations`. Both read the outcome from the run's summary.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
from pathlib import Path
from typing import Any

from mspsf.runs.validate_job import REGRESSION_SECTION, add_validate_arguments, main_validate
from mspsf.validate import FAILING

__all__ = ["failing_entries", "run_job"]


def run_job(
    folder: Path, options: list[str], context: contextlib.AbstractContextManager | None = None
) -> dict[str, Any]:
    """Run ``mspsf validate -q OPTIONS`` with reports in ``folder/reports`` (the store is whatever the
    options say), inside ``context`` if given, its printed table dropped; its summary, with
    ``exit_status`` added. Inside a context the analysis stays in this process (``--workers 1``
    unless the options say otherwise): a change the context makes to the code here does not reach
    spawned workers."""
    parser = argparse.ArgumentParser(prog="mspsf validate")
    add_validate_arguments(parser)
    in_process = ["--workers", "1"] if context is not None else []
    args = parser.parse_args(["-q", "--reports", str(folder / "reports"), *in_process, *options])
    with context or contextlib.nullcontext(), contextlib.redirect_stdout(io.StringIO()):
        status = main_validate(args)  # its table goes nowhere; its failures still reach stderr
    newest = max((folder / "reports").glob("*/summary.json"), key=lambda p: p.stat().st_mtime)
    summary = json.loads(newest.read_text())
    summary["exit_status"] = status
    return summary


def failing_entries(summary: dict[str, Any]) -> list[dict[str, Any]]:
    """The rows of a summary's regression check that fail the job, largest |score| first."""
    (section,) = [s for s in summary["sections"] if s["title"] == REGRESSION_SECTION]
    rows = [row for row in section["rows"] if row.get("status") in FAILING]
    return sorted(
        rows, key=lambda row: -abs(row["score"]) if math.isfinite(row["score"] or math.nan) else 0.0
    )
