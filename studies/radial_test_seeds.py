"""The statistics of tests/mc/test_mc_radial.py on other seed sets than the test's own (seeds 40-55).

    OMP_NUM_THREADS=1 .venv/bin/python studies/radial_test_seeds.py 580158635 857676223 ...

For each seed base (16 batches from it) the script prints every test's statistic and its
deliberately wrong control, so that the ranges in the test's docstrings can be re-measured. With no
arguments it draws six bases at random. About 30 s per base on the 2-core machine.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "mc"))

import test_mc_radial as t


def main(argv: list[str]) -> None:
    rng = random.SystemRandom()
    bases = [int(a) for a in argv] or [rng.randrange(10**6, 10**9) for _ in range(6)]
    for base in bases:
        runs = t.simulate_runs(base)
        slab, shifted = t.slab_map_z(runs), t.slab_map_z(runs, 0.25)
        print(
            f"seeds {base}-{base + t.BATCHES - 1}: slab map t {slab[0]:+.2f} (60 mm) {slab[1]:+.2f} "
            f"(120 mm), shifted {shifted[0]:+.2f} {shifted[1]:+.2f}; track vs collision z^2 "
            f"{t.track_vs_collision_z2(runs):.2f}, x1.1 {t.track_vs_collision_z2(runs, 1.1):.2f}; variance "
            f"ratio {t.variance_ratio(runs):.2f}; first collisions t {t.first_collision_z(runs):+.2f}, "
            f"b x1.03 {t.first_collision_z(runs, 1.03 * t.B):+.1f}",
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1:])
