"""Where `mspsf validate` spends its time: each phase's seconds, measured in one run.

Runs the job (quick default unless options are given) on a store, under :mod:`cProfile`, and prints
the cumulative seconds of its phases: the Monte Carlo batches (simulated or read from the store), the
store reads alone, the analysis of every b (its fits, the engine cross-check and the theories' rows
with their transport solves, on ``--workers`` processes: the wall time; with ``--workers 1`` also each
part's), the volpath spot check, the figures and report (drawn on the workers), and the whole run;
plus the load average, since other
processes on the same cores distort it. A warm store (every batch and render cached) measures the
re-analysis; an empty one the whole job. No pass/fail.

    .venv/bin/python benchmarks/validate_phases.py --store STORE [-- VALIDATE OPTIONS]
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import tempfile
import time

from mspsf.runs.validate_job import add_validate_arguments, main_validate

PHASES = {
    "Monte Carlo batches (simulated or loaded)": ("mspsf/runs/validation.py", "simulate_all"),
    "  of which store reads": ("mspsf/store.py", "_read"),
    "fits and engine cross-check of every b (wall)": ("mspsf/runs/validation.py", "analyse_every_b"),
    "  fits, in this process (--workers 1)": ("mspsf/runs/validation.py", "measure_main"),
    "  engine cross-check, in this process (--workers 1)": (
        "mspsf/runs/engine_crosscheck.py",
        "compare_engines",
    ),
    "  of which the theories' rows (transport solves), --workers 1": (
        "mspsf/runs/validation_theories.py",
        "theory_rows",
    ),
    "volpath spot check": ("mspsf/runs/side_views.py", "volpath_spot_renders"),
    "figures and report": ("mspsf/reports/html.py", "write_report"),
    "whole job": ("mspsf/runs/validate_job.py", "main_validate"),
}


def _cumulative(stats: pstats.Stats, path: str, function: str) -> float:
    return sum(
        row[3] for (file, _, name), row in stats.stats.items() if file.endswith(path) and name == function
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", required=True, help="the store to run on (warm: a re-analysis)")
    parser.add_argument("options", nargs="*", help="options of mspsf validate, after --")
    args = parser.parse_args()
    job = argparse.ArgumentParser()
    add_validate_arguments(job)
    with tempfile.TemporaryDirectory() as reports:
        job_args = job.parse_args(["-q", "--store", args.store, "--reports", reports, *args.options])
        profile = cProfile.Profile()
        start = time.perf_counter()
        profile.runcall(main_validate, job_args)
        wall = time.perf_counter() - start
    stats = pstats.Stats(profile)
    print(f"load average at the end: {os.getloadavg()[0]:.2f} (1 min)")
    for label, (path, function) in PHASES.items():
        print(f"{label:45s} {_cumulative(stats, path, function):8.1f} s")
    print(f"{'wall (profiled)':45s} {wall:8.1f} s")


if __name__ == "__main__":
    main()
