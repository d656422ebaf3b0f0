"""What `mspsf validate` detects: each deliberate perturbation run through the job (docs/validation.md).

    .venv/bin/python studies/detection_power.py --reports /tmp/power

For each perturbation of :mod:`mspsf.runs.perturbations` the quick default runs in a fresh store
(``--reports/<name>/store``) against the shipped reference; the table gives the exit code, how many
entries fail the regression check and by how much (the largest scores, in combined standard errors),
and how many comparisons of the two Monte Carlo engines disagree.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mspsf.runs.perturbations import PERTURBATIONS, perturbed
from mspsf.runs.verdict_studies import failing_entries, run_job


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reports", required=True, help="folder for one sub-folder per perturbation")
    parser.add_argument("--only", nargs="+", choices=list(PERTURBATIONS), default=list(PERTURBATIONS))
    parser.add_argument("extra", nargs="*", help="more `mspsf validate` options (after --)")
    args = parser.parse_args()
    root = Path(args.reports)
    print(
        f"{'perturbation':<16}{'exit':>5}{'failing':>9}{'regressions':>13}{'engines disagree':>18}"
        "  largest scores"
    )
    for name in args.only:
        folder = root / name
        if folder.exists() and any(folder.glob("reports/*/summary.json")):
            print(f"{folder} holds an earlier run; give an empty --reports folder", file=sys.stderr)
            return 2
        summary = run_job(folder, ["--store", str(folder / "store"), *args.extra], perturbed(name))
        failing = failing_entries(summary)
        regressions = [row for row in failing if row["status"] == "fail"]
        disagree = sum(1 for f in summary["failures"] if f.startswith("DISAGREEMENT"))
        top = ", ".join(f"{row['quantity']} {row['score']:+.1f}" for row in regressions[:3])
        print(
            f"{name:<16}{summary['exit_status']:>5}{len(failing):>9}{len(regressions):>13}"
            f"{disagree:>18}  {top}"
        )
        (folder / "failing.json").write_text(json.dumps(failing, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
