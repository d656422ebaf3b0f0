"""The regression check's false-alarm rate over seeds that played no part in choosing its rule.

    .venv/bin/python studies/false_alarms.py --runs 10 --store /tmp/false-alarms

Each run is the quick default's main Monte Carlo of every b (1e7 photons per b in 8 batches) at seed
20, 30, ... (``--first-seed``; the reference is seed 7, the default seed 1, the calibration runs
2000-2019), measured exactly as `mspsf validate`
measures it (:func:`mspsf.runs.validation.measure_main`) and checked against the shipped reference
file. The comparisons of the two engines and the volpath spot check, which `mspsf validate` also
runs, have their own false-alarm control (99.9 % bounds) and are not part of this count.
"""

from __future__ import annotations

import argparse
import sys
import time

from mspsf import validate as va
from mspsf.runs.analysis_pool import AnalysisPool, default_workers
from mspsf.runs.interval_coverage import seed_measurements
from mspsf.runs.validation import REFERENCE_FILE, ValidationConfig
from mspsf.store import Store


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="independent seeds (>= 1)")
    parser.add_argument("--store", default="store", help="result cache folder")
    parser.add_argument("--first-seed", type=int, default=20, help="first seed (then every 10th)")
    args = parser.parse_args()
    if args.runs < 1:
        parser.error(f"--runs {args.runs}: need >= 1")
    config = ValidationConfig()
    references = va.load_reference_file(REFERENCE_FILE)
    if args.first_seed < 20 or args.first_seed % 10:
        parser.error(
            f"--first-seed {args.first_seed}: need a multiple of 10, >= 20 (below are the job's own)"
        )
    seeds = range(args.first_seed, args.first_seed + 10 * args.runs, 10)
    start = time.perf_counter()
    with AnalysisPool(default_workers()) as pool:
        measurements = seed_measurements(
            config,
            seeds,
            Store(args.store),
            on_seed=lambda stage, s: print(
                f"seed {s} {stage} ({time.perf_counter() - start:.0f} s)", file=sys.stderr
            ),
            pool=pool,
        )
    alarms = 0
    print(f"{len(references)} entries; {config.photons:.0e} photons per b in {config.batches} batches")
    print(f"{'seed':>5}{'max |score|':>13}{'t* (min)':>10}  failures")
    for seed, measured in measurements.items():
        results = va.check(measured, references, run_dof=config.batches - 1, photons=config.photons)
        compared = [r for r in results if r.status in ("pass", "fail")]
        worst = max(abs(r.score) for r in compared)
        crit = min(r.critical for r in compared)
        failing = [
            f"{r.name} {r.status}" + (f" {r.score:+.2f}" if r.status == "fail" else "")
            for r in results
            if not r.passed
        ]
        alarms += bool(failing)
        print(f"{seed:>5}{worst:>13.2f}{crit:>10.2f}  {'; '.join(failing) or '-'}")
    print(f"{alarms} of {len(measurements)} runs with any failing entry")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
