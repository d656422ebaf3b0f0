"""Parallel scaling of a sweep: the same sweep on 1 and 2 local Dask workers, side by side.

Each run starts from an empty store (nothing cached) and is timed from the call to
:func:`mspsf.runs.sweep.run_sweep` to its return, so the cluster's start-up, the workers' Dr.Jit
kernel compilation and the analyses are included. Every worker runs ``--threads`` Dr.Jit threads
(default 1, so that one worker uses one core and the comparison measures the task distribution,
not Dr.Jit's own threading); the in-process run (Dr.Jit's default: all cores) is printed as well.
The datasets of all runs are checked to be identical. Prints wall times and the parallel
efficiency ``T(1 worker) / (2 T(2 workers))``, and the load average, since other processes on
the same cores distort it. No pass/fail.

    .venv/bin/python benchmarks/sweep_scaling.py [SWEEP.toml] [--photons N] [--threads T] [--repeat K]
        [--no-in-process]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from pathlib import Path

import mspsf  # noqa: F401  (before drjit)
from mspsf.runs.sweep import run_sweep
from mspsf.runs.sweep_spec import load_sweep
from mspsf.store import Store

DEFAULT_SWEEP = Path(__file__).resolve().parents[1] / "examples" / "sweep_b_g.toml"


def _timed(spec, **kwargs):
    with tempfile.TemporaryDirectory(prefix="mspsf-sweep-bench-") as root:
        start = time.perf_counter()
        ds = run_sweep(spec, Store(root), progress=False, **kwargs)
        return time.perf_counter() - start, ds


def main(argv: list[str] | None = None) -> None:
    import xarray as xr

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", nargs="?", default=str(DEFAULT_SWEEP), help="sweep file (TOML)")
    parser.add_argument("--photons", type=float, default=1e6, help="photons per point (overrides the file)")
    parser.add_argument("--threads", type=int, default=1, help="Dr.Jit threads per Dask worker")
    parser.add_argument("--no-in-process", action="store_true", help="skip the in-process reference run")
    parser.add_argument(
        "--repeat", type=int, default=1, help="alternating timed runs of each; the best counts"
    )
    args = parser.parse_args(argv)

    spec = load_sweep(args.sweep)
    spec = dataclasses.replace(spec, fixed={**spec.fixed, "photons": int(args.photons)})
    points = len(spec.points())
    print(
        f"sweep {args.sweep}: {points} points x {spec.batches} batches, {int(args.photons):.3g} photons "
        f"per point; {os.cpu_count()} CPU cores; {args.threads} Dr.Jit thread(s) per worker"
    )
    load = os.getloadavg()
    best: dict[str, float] = {}
    datasets = {}
    runs = {
        "1 Dask worker": {"workers": 1, "threads": args.threads},
        "2 Dask workers": {"workers": 2, "threads": args.threads},
    }
    if not args.no_in_process:
        runs = {"in-process (Dr.Jit default threads)": {}, **runs}
    for _ in range(max(1, args.repeat)):
        for name, kwargs in runs.items():
            seconds, datasets[name] = _timed(spec, **kwargs)
            best[name] = min(best.get(name, seconds), seconds)
    rows = list(best.items())
    one, two = best["1 Dask worker"], best["2 Dask workers"]
    ds1, ds2 = datasets["1 Dask worker"], datasets["2 Dask workers"]
    reference = datasets.get("in-process (Dr.Jit default threads)")
    xr.testing.assert_identical(ds1, ds2)
    if reference is not None:
        xr.testing.assert_identical(reference, ds1)
    print(f"{'run':<40}{'wall [s]':>10}  (best of {max(1, args.repeat)})")
    for name, seconds in rows:
        print(f"{name:<40}{seconds:>10.1f}")
    print(f"speed-up 2 vs 1 worker: {one / two:.2f}; parallel efficiency: {one / (2 * two):.0%}")
    print(
        f"load average before / after: {load[0]:.2f} / {os.getloadavg()[0]:.2f} "
        "(above about 1 before the start, other processes share the cores and the numbers are unreliable)"
    )
    print("datasets identical across runs: yes")


if __name__ == "__main__":
    main()
