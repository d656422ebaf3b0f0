"""Cost of the transport solver beside the Monte Carlo's for the same precision, one medium, all distances.

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python benchmarks/transport_cost.py
    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python benchmarks/transport_cost.py --baseline /tmp/wt

Both run side by side in one process on the tank of ``studies/transport_media.py`` (``--medium``,
default b = 0.2 /mm, g = 0.9; a = 0.0003 /mm, 184 mm, 1 mm annuli to 500 mm, 4 mm x bins over the whole
slab, the 5 degree filter). The solver (the discretisation chosen for the medium,
``TransportDiscretisation.for_medium``) is timed over ``--repeats`` calls. Its precision,
``--precision``, is the largest change of a width (rms radius, r50, r90 of the scattered fluence and of
the filtered event density at 30-180 mm) when an order of the discretisation is doubled, as measured
by ``studies/transport_convergence.py`` (too slow to repeat here). The Monte Carlo runs ``--photons``
in 8 seed batches (timed, fresh seeds, a temporary store); the photons it would need for a 95 %
jackknife half-width equal to that precision on the worst of the same widths follow from the
1/sqrt(N) law, and its time from the measured seconds. Seconds on this machine; the last line sums it
up with the load averages (1, 5, 15 min) before and after and whether the issue's 10 s is met.

``--baseline TREE`` (a checkout of older code, e.g. ``git worktree add /tmp/wt HEAD``) times the
solve of that tree's package beside this one's, alternating, each solve in a fresh process with the
package first on its path, best of ``--repeats`` each, and prints the ratios of the wall and of the
process CPU seconds (no Monte Carlo).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "studies"))
from transport_convergence import ALL_MEDIA
from transport_media import DX, LENGTH, MAX_ANGLE, run_spec

from mspsf.model.transport import TransportDiscretisation, transport_tallies
from mspsf.scene import Medium
from mspsf.validate.radial import RADIAL_STATISTICS, radial_width_table
from mspsf.validate.radial_profiles import radial_profiles

DISTANCES = (30.0, 60.0, 90.0, 120.0, 150.0, 180.0)
STATISTICS = ("rms_radius", "r50", "r90")
VARIABLES = ("radial_fluence", "radial_slice")
R_EDGES = np.arange(0.0, 501.0)
X_EDGES = np.arange(0.0, LENGTH + DX / 2, DX)
X = 0.5 * (X_EDGES[1:] + X_EDGES[:-1])
TARGET = 10.0
"""The issue's cost bound for one medium, all distances (s)."""
PRECISION = 0.00065
"""The solver's width precision at b = 0.2 /mm, g = 0.9 (``--precision`` for another medium): the
largest change of an rms radius, r50 or r90 when an order of the chosen discretisation is doubled
(issue 25's fifth pass: slice r50 0.065 % with the polar nodes, 0.054 % with the frequencies;
studies/transport_convergence.py --chosen, docs/transport.md)."""


def solver_widths(medium: Medium, disc: TransportDiscretisation) -> tuple[np.ndarray, float]:
    """Widths (variable, statistic, distance) of the solver's profiles (mm) and the solve's seconds."""
    start = time.perf_counter()
    tallies = transport_tallies(medium, LENGTH, R_EDGES, X_EDGES, math.radians(MAX_ANGLE), disc)
    seconds = time.perf_counter() - start
    out = np.empty((len(VARIABLES), len(STATISTICS), len(DISTANCES)))
    for v, variable in enumerate(VARIABLES):
        profiles = radial_profiles(getattr(tallies, variable), X, DISTANCES)
        for s, stat in enumerate(STATISTICS):
            out[v, s] = [RADIAL_STATISTICS[stat](R_EDGES, p).value for p in profiles]
    return out, seconds


def mc_half_widths(medium: Medium, photons: int) -> tuple[np.ndarray, float]:
    """Relative 95 % jackknife half-widths (variable, statistic, distance) of the Monte Carlo, seconds."""
    from mspsf.runs.mc_batches import run_batches
    from mspsf.store import Store

    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        ds = run_batches(run_spec(medium, photons, seed=int(time.time()) % 100_000), Store(folder))
        seconds = time.perf_counter() - start
    out = np.empty((len(VARIABLES), len(STATISTICS), len(DISTANCES)))
    for v, variable in enumerate(VARIABLES):
        tally = ds[variable].transpose("batch", "order", "r", "x").values[:, :, : R_EDGES.size - 1]
        profiles = radial_profiles(tally, ds["x"].values, DISTANCES)  # (batch, d, r)
        for d in range(len(DISTANCES)):
            table = radial_width_table(R_EDGES, profiles[:, d], statistics=STATISTICS)
            for s, stat in enumerate(STATISTICS):
                est = table[stat]
                out[v, s, d] = 0.5 * (est.high - est.low) / est.value
    return out, seconds


def solve_seconds(medium_name: str, tree: Path) -> tuple[float, float]:
    """Wall and CPU seconds of one solve (as :func:`solver_widths`) by the package of ``tree``, in a
    fresh process."""
    child = subprocess.run(
        [sys.executable, __file__, "--medium", medium_name, "--solve-once"],
        env={**os.environ, "PYTHONPATH": str(tree)},
        capture_output=True,
        text=True,
        check=True,
    )
    wall, cpu = child.stdout.split()[-2:]
    return float(wall), float(cpu)


def side_by_side(medium_name: str, baseline: Path, repeats: int) -> None:
    """Alternating solves of ``baseline``'s package and this tree's; best of ``repeats`` each, the ratios
    of the wall seconds and of the process's CPU seconds (the less sensitive to the other jobs)."""
    trees = {"baseline": baseline.resolve(), "this tree": Path(__file__).resolve().parents[1]}
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in trees}
    load_before = os.getloadavg()
    for _ in range(repeats):
        for name, tree in trees.items():
            times[name].append(solve_seconds(medium_name, tree))
    best = {name: np.min(np.asarray(t), axis=0) for name, t in times.items()}
    for name, tree in trees.items():
        listed = ", ".join(f"{w:.2f}/{c:.2f}" for w, c in times[name])
        print(f"{name} ({tree}): best {best[name][0]:.2f} s wall, {best[name][1]:.2f} s CPU (all {listed})")
    loads = "/".join(f"{v:.1f}" for v in (*load_before, *os.getloadavg()))
    (old_wall, old_cpu), (new_wall, new_cpu) = best["baseline"], best["this tree"]
    print(
        f"RESULT transport solve ({medium_name}, all distances), alternating, best of {repeats}: baseline "
        f"{old_wall:.2f} s ({old_cpu:.2f} s CPU), this tree {new_wall:.2f} s ({new_cpu:.2f} s CPU): "
        f"{old_wall / new_wall:.2f}x faster ({old_cpu / new_cpu:.2f}x in CPU); "
        f"load before/after (1/5/15 min) {loads}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photons", type=float, default=1e7, help="Monte Carlo photons (8 batches)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--medium", choices=list(ALL_MEDIA), default="b0.2_g0.9")
    parser.add_argument(
        "--precision", type=float, default=PRECISION, help="the solver's relative width precision"
    )
    parser.add_argument("--baseline", type=Path, help="a tree of older code to time beside this one")
    parser.add_argument("--solve-once", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    medium = ALL_MEDIA[args.medium]
    if args.solve_once:
        cpu = time.process_time()
        wall = solver_widths(medium, TransportDiscretisation.for_medium(medium))[1]
        print(wall, time.process_time() - cpu)
        return 0
    if args.baseline is not None:
        side_by_side(args.medium, args.baseline, args.repeats)
        return 0
    load_before = os.getloadavg()
    base = TransportDiscretisation.for_medium(medium)
    times = []
    for _ in range(args.repeats):
        _, seconds = solver_widths(medium, base)
        times.append(seconds)
    precision = args.precision
    print(
        f"solver {base}: best of {args.repeats} {min(times):.2f} s "
        f"(all {', '.join(f'{t:.2f}' for t in times)})"
    )
    half, mc_seconds = mc_half_widths(medium, int(args.photons))
    worst = float(np.nanmax(half))
    needed = args.photons * (worst / precision) ** 2
    print(
        f"Monte Carlo {args.photons:.3g} photons: {mc_seconds:.1f} s, worst relative 95 % half-width "
        f"{100 * worst:.3f} % (median {100 * float(np.nanmedian(half)):.3f} %)"
    )
    mc_needed = mc_seconds * needed / args.photons
    print(
        f"  for a half-width of {100 * precision:.3f} %: {needed:.3g} photons, about {mc_needed:.3g} s; "
        f"ratio to the solver {mc_needed / min(times):.3g}"
    )
    loads = "/".join(f"{v:.1f}" for v in (*load_before, *os.getloadavg()))
    verdict = "met" if min(times) <= TARGET else "NOT met"
    print(
        f"RESULT transport solve ({args.medium}, all distances) best of {args.repeats} {min(times):.2f} s, "
        f"target {TARGET:.0f} s {verdict}; Monte Carlo for the same {100 * precision:.3f} % precision "
        f"about {mc_needed:.3g} s ({mc_needed / min(times):.3g}x); load before/after (1/5/15 min) {loads}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
