"""Scattering events per second: the Dr.Jit engine vs a plain numpy implementation of the same walk.

Both walk the paper's densest medium (a = 0.0003 /mm, b = 0.4611 /mm, HG g = 0.9) in the default
tank, in one run, side by side; the engine records the validation's tallies (slice, fluence, axis,
escape). Prints events/s of each, their ratio, and the time 3e7 photons take (measured with
``--full``, else extrapolated from the timed run). Timings on a shared machine fluctuate: the best
of ``--repeat`` runs is reported. No pass/fail.

    .venv/bin/python benchmarks/mc_throughput.py [--photons N] [--numpy-photons N] [--repeat K] [--full]
"""

from __future__ import annotations

import argparse
import time

import mspsf  # noqa: F401  (before drjit)
from mspsf.mc import simulate
from mspsf.mc.numpy_walk import numpy_walk
from mspsf.scene import HenyeyGreenstein, Medium, Tank

TALLIES = ("slice", "fluence", "axis", "escape")
PAPER_PHOTONS = 30_000_000


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photons", type=int, default=1 << 22, help="engine photons per timed run")
    parser.add_argument("--numpy-photons", type=int, default=20_000, help="numpy photons per timed run")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs of each; the best is reported")
    parser.add_argument("--scattering", type=float, default=0.4611, help="b in 1/mm")
    parser.add_argument("--backend", default=None, help="llvm (default) or cuda")
    parser.add_argument("--full", action="store_true", help="also run 3e7 photons with the engine")
    args = parser.parse_args(argv)

    tank = Tank(Medium(0.0003, args.scattering, HenyeyGreenstein(0.9)))
    print(
        f"tank {tank.length} x {tank.width} x {tank.height} mm, "
        f"a = 0.0003 /mm, b = {args.scattering} /mm, g = 0.9"
    )
    simulate(tank, 20_000, seed=99, tallies=TALLIES, backend=args.backend, progress=False)  # compile

    engine_rate, engine_per_photon, backend = 0.0, 0.0, ""
    numpy_rate = 0.0
    for k in range(args.repeat):
        start = time.perf_counter()
        r = simulate(tank, args.photons, seed=k, tallies=TALLIES, backend=args.backend, progress=False)
        seconds = time.perf_counter() - start
        engine_rate = max(engine_rate, r.events / seconds)
        engine_per_photon = r.events_per_photon
        backend = r.backend
        q = numpy_walk(tank, args.numpy_photons, seed=k)
        numpy_rate = max(numpy_rate, q.events / q.seconds)
        print(
            f"run {k}: engine {r.events / seconds / 1e6:8.1f} M events/s ({args.photons} photons, "
            f"{r.events_per_photon:.1f} events/photon, {seconds:.2f} s)   "
            f"numpy {q.events / q.seconds / 1e6:6.2f} M events/s "
            f"({args.numpy_photons} photons, {q.seconds:.2f} s)"
        )
    print(f"engine ({backend}, tallies {', '.join(TALLIES)}): {engine_rate / 1e6:.1f} M scattering events/s")
    print(f"numpy reference walk (slice + escape):      {numpy_rate / 1e6:.2f} M scattering events/s")
    print(f"ratio engine / numpy: {engine_rate / numpy_rate:.1f}x")
    estimate = PAPER_PHOTONS * engine_per_photon / engine_rate
    print(f"3e7 photons: {estimate:.1f} s (extrapolated from the best run)")
    if args.full:
        r = simulate(tank, PAPER_PHOTONS, seed=1234, tallies=TALLIES, backend=args.backend, progress=True)
        print(
            f"3e7 photons: {r.seconds:.1f} s measured ({r.events / r.seconds / 1e6:.1f} M events/s, "
            f"{r.truncated_photons} truncated)"
        )


if __name__ == "__main__":
    main()
