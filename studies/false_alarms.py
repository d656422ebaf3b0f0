"""The unperturbed job's false-alarm rate over seeds that played no part in choosing its rule.

    .venv/bin/python studies/false_alarms.py --runs 10 --folder /tmp/false-alarms

Runs the quick default of `mspsf validate` at seeds 20, 30, ..., (every run of the job uses seeds
``seed`` to ``seed + 5``; the reference is seed 7, the default seed 1) against the shipped reference,
in one store under ``--folder``, and prints per seed the failures: regression-check entries (by
status) and the comparisons of the two engines and the volpath spot check.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mspsf.runs.verdict_studies import failing_entries, run_job


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10, help="independent seeds (>= 1)")
    parser.add_argument("--folder", required=True, help="folder for the store and the reports")
    parser.add_argument("extra", nargs="*", help="more `mspsf validate` options (after --)")
    args = parser.parse_args()
    if args.runs < 1:
        parser.error(f"--runs {args.runs}: need >= 1")
    folder = Path(args.folder)
    alarms = 0
    print(f"{'seed':>5}{'exit':>5}  failures")
    for seed in range(20, 20 + 10 * args.runs, 10):
        summary = run_job(folder, ["--seed", str(seed), "--store", str(folder / "store"), *args.extra])
        entries = [
            f"{row['quantity']} {row['status']} {row['score']:+.2f}" for row in failing_entries(summary)
        ]
        others = [f for f in summary["failures"] if f.startswith("DISAGREEMENT")]
        alarms += summary["exit_status"] != 0
        print(f"{seed:>5}{summary['exit_status']:>5}  {'; '.join(entries + others) or '-'}", flush=True)
    print(f"{alarms} of {args.runs} runs failed")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
