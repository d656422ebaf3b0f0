"""Figure of merit of the width estimators: today's slab FWHM against the radial tallies, side by side.

For b = 0.1, 0.2, 0.4611 /mm (a = 0.0003 /mm, HG g = 0.9, the validation tank, 5 degree filter) each
estimator's tally is simulated alone in ``--batches`` independent seed batches and timed; the width at
60, 120 and 180 mm is measured on the mean of all batches with a delete-one jackknife error over them.
FOM = 1 / (relative variance x seconds): more photons per second and less variance per photon both
count. Estimators:

* ``slab``: today's estimator, the ``slice`` tally in the laser plane |y| < 2 mm (collision score,
  every order), the naive half-maximum FWHM of ``mspsf.validate.fwhm``;
* ``radial``: the ``radial`` tally (collision score, the validation's default), first collisions
  left out, the FWHM of the smooth core fit (``fwhm_smooth``) and the second-moment and 50 %
  encircled radii;
* ``radial_track_length``: the same with the track-length score.

Prints each FOM and the ratio to ``slab``; a width the run cannot resolve (NaN, or an interval wider
than the value) prints as ``unresolved``. No pass/fail.

    .venv/bin/python benchmarks/estimator_fom.py [--photons 2e6] [--batches 8]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import mspsf  # noqa: F401  (before drjit)
from mspsf.mc import TallyGrid, simulate
from mspsf.scene import HenyeyGreenstein, Medium, Tank
from mspsf.validate import cross_sections, fwhm, jackknife
from mspsf.validate.radial import encircled_radius, fwhm_smooth, second_moment_radius
from mspsf.validate.radial_profiles import radial_profiles

DISTANCES = (60.0, 120.0, 180.0)
GRID = TallyGrid(dx=4.0, dz=1.0, dy=4.0, dr=1.0)


def _run(tank: Tank, tally: str, photons: int, batches: int, seed: int) -> tuple[list, float]:
    simulate(tank, 1000, seed=10**6, tallies=[tally], grid=GRID, progress=False)  # compile outside the clock
    start = time.perf_counter()
    runs = [
        simulate(tank, photons // batches, seed=seed + i, tallies=[tally], grid=GRID, progress=False)
        for i in range(batches)
    ]
    return runs, time.perf_counter() - start


def _fom(estimate, seconds: float) -> float:
    if not (estimate.ok and estimate.has_interval) or estimate.stderr >= abs(estimate.value):
        return math.nan
    return 1.0 / ((estimate.stderr / estimate.value) ** 2 * seconds)


def _slab_widths(runs: list) -> list:
    x, z = runs[0].x, runs[0].z
    profiles, _ = cross_sections(np.array([r.slice for r in runs]), x, z, DISTANCES)
    return [{"fwhm": jackknife(profiles[:, j], lambda p: fwhm(z, p))} for j in range(len(DISTANCES))]


def _radial_widths(runs: list, variable: str) -> list:
    edges = runs[0].grid.r_edges
    profiles = radial_profiles(np.array([getattr(r, variable) for r in runs]), runs[0].x, DISTANCES)
    statistics = {
        "fwhm": lambda p: fwhm_smooth(edges, p),
        "rms": lambda p: second_moment_radius(edges, p),
        "r50": lambda p: encircled_radius(edges, p, 0.5),
    }
    return [
        {name: jackknife(profiles[:, j], stat) for name, stat in statistics.items()}
        for j in range(len(DISTANCES))
    ]


def _cell(value: float) -> str:
    return "unresolved" if not math.isfinite(value) else f"{value:.3g}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--photons", type=float, default=2e6, help="photons per estimator and b (default 2e6)"
    )
    parser.add_argument("--batches", type=int, default=8, help="independent seed batches (default 8)")
    parser.add_argument("--scatterings", type=float, nargs="+", default=[0.1, 0.2, 0.4611], help="b in 1/mm")
    args = parser.parse_args(argv)
    photons = int(args.photons)
    print(f"{photons:.3g} photons per estimator and b in {args.batches} batches; FOM = 1 / (rel. var. x s)")
    print(
        "b [1/mm] | x [mm] | estimator | statistic | value [mm] +- stderr | seconds | FOM | FOM / slab FWHM"
    )
    for b in args.scatterings:
        tank = Tank(Medium(0.0003, b, HenyeyGreenstein(0.9)))
        slab_runs, slab_s = _run(tank, "slice", photons, args.batches, seed=1000)
        results = {"slab": (_slab_widths(slab_runs), slab_s)}
        for tally, variable in (
            ("radial", "radial_slice"),
            ("radial_track_length", "radial_slice_track_length"),
        ):
            runs, seconds = _run(tank, tally, photons, args.batches, seed=2000)
            results[tally] = (_radial_widths(runs, variable), seconds)
        for j, x in enumerate(DISTANCES):
            base = _fom(results["slab"][0][j]["fwhm"], results["slab"][1])
            for name, (widths, seconds) in results.items():
                for stat, est in widths[j].items():
                    fom = _fom(est, seconds)
                    ratio = _cell(fom / base) if math.isfinite(base) else "slab unresolved"
                    print(
                        f"{b:g} | {x:g} | {name} | {stat} | {est.value:.4g} +- {est.stderr:.2g} | "
                        f"{seconds:.1f} | {_cell(fom)} | {ratio}"
                    )


if __name__ == "__main__":
    main()
