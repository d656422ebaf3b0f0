"""Coverage of the validation's 95 % intervals over independent seeds (the table in docs/validation.md).

    .venv/bin/python studies/interval_coverage.py --seeds 20 --photons 2e6 --store /tmp/coverage-store

Each seed (1000, 1001, ...: no other run of the project uses them; or ``--seed-list``) runs the main
Monte Carlo of every b of the validation at ``--photons`` per b in 8 batches and measures every
checked quantity with its jackknife-t interval; the table counts, per family, how often an interval
holds the all-seeds mean.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

from mspsf.runs.analysis_pool import AnalysisPool, default_workers
from mspsf.runs.interval_coverage import coverage_rows, quantity_coverage, seed_measurements
from mspsf.runs.validation import ValidationConfig
from mspsf.store import Store

FIRST_SEED = 1000
WORST = 0.8


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20, help="independent seeds (>= 2), from 1000 up")
    parser.add_argument(
        "--seed-list",
        type=int,
        nargs="+",
        default=None,
        help="these seeds instead (e.g. runs already cached)",
    )
    parser.add_argument("--photons", type=float, default=2e6, help="photons per b per seed")
    parser.add_argument("--store", default="store", help="result cache folder")
    parser.add_argument("--json", default=None, help="also write the rows and per-seed values to this file")
    args = parser.parse_args()
    seeds = args.seed_list or list(range(FIRST_SEED, FIRST_SEED + args.seeds))
    if len(set(seeds)) < 2 or not args.photons >= 8:
        parser.error(f"--seeds {args.seeds} / --photons {args.photons}: need >= 2 seeds and >= 8 photons")
    config = dataclasses.replace(ValidationConfig(), photons=int(args.photons))
    start = time.perf_counter()

    def progress(stage: str, seed: int) -> None:
        print(f"seed {seed} {stage} ({time.perf_counter() - start:.0f} s)", file=sys.stderr)

    with AnalysisPool(default_workers()) as pool:
        measurements = seed_measurements(config, seeds, Store(args.store), on_seed=progress, pool=pool)
    rows = coverage_rows(measurements)
    print(
        f"{config.photons:.2g} photons per b in {config.batches} batches, {len(seeds)} seeds, "
        "jackknife-t 95 % intervals"
    )
    print(
        f"{'family':<16}{'quantities':>11}{'cases':>7}{'coverage':>10}  {'95 % interval':<16}"
        f"{'scatter/se':>11}"
    )
    for r in rows:
        interval = f"[{r['coverage low']:.3f}, {r['coverage high']:.3f}]"
        print(
            f"{r['family']:<16}{r['quantities']:>11}{r['cases']:>7}{r['coverage']:>10.3f}  {interval:<16}"
            f"{r['scatter / stderr (median)']:>11.2f}"
        )
    worst = {n: c for n, c in quantity_coverage(measurements).items() if c.share < WORST}
    print(
        f"quantities whose own coverage is below {WORST} (for an exact 95 % interval and 20 seeds the "
        "chance is 0.3 %):"
    )
    for name, c in sorted(worst.items(), key=lambda item: item[1].share):
        print(f"  {name:<40} coverage {c.share:.2f} over {c.cases}, scatter / stderr {c.ratio:.2f}")
    if args.json:
        values = {s: {n: e.to_dict() for n, e in m.items()} for s, m in measurements.items()}
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "measurements": values}, f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
