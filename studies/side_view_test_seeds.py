"""The statistics of tests/mc/test_single_scatter_side_view.py on other seed sets than its own (0-15).

    OMP_NUM_THREADS=1 .venv/bin/python studies/side_view_test_seeds.py 580158635 857676223 ...

For each seed base and estimator (custom tracer, Mitsuba light tracer, volpath) the script prints the
largest pixel |t| against its Bonferroni bound and the beam total's ratio to the closed form, for the
true medium and for the two wrong ones the test must reject (g 0.89, b 5 % high). With no arguments it
draws five bases at random.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "mc"))

import test_single_scatter_side_view as t

MEDIA = {"true": {}, "g 0.89": {"g": 0.89}, "b +5 %": {"scattering": 0.21}}


def main(argv: list[str]) -> None:
    rng = random.SystemRandom()
    bases = [int(a) for a in argv] or [rng.randrange(10**6, 10**9) for _ in range(5)]
    for base in bases:
        views = t.single_scatter_views(base)
        for estimator, estimates in views.items():
            parts = []
            for label, medium in MEDIA.items():
                s = t._check(estimates, t.closed_form_side_view(t._tank(**medium), t.GRID))
                parts.append(
                    f"{label}: max|t| {s['max_abs_z']:.2f} / {s['z_bound']:.2f}, total {s['total_ratio']:.4f}"
                )
            print(f"seeds {base}+: {estimator:8s} " + "; ".join(parts), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
