"""The statistics of tests/mc/test_compare_totals.py on other seeds than the tests' own (12, 13).

    .venv/bin/python studies/compare_totals_seeds.py 580158635 857676223 ...

With no arguments it draws five seeds at random. Numpy only, a few seconds per seed.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "mc"))

import test_compare_totals as t


def main(argv: list[str]) -> None:
    rng = random.SystemRandom()
    seeds = [int(a) for a in argv] or [rng.randrange(10**6, 10**9) for _ in range(5)]
    for seed in seeds:
        kept, total = t.cv_cut_ratios(seed)
        false_alarms, found = t.false_alarms_and_found(seed)
        print(f"seed {seed}: kept-bin ratio {kept:.4f}, totals' ratio {total:.4f}; false alarms "
              f"{false_alarms} of 400, 15 % error found {found} of 400", flush=True)  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
