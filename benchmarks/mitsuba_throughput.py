"""Scattering events per second: the Mitsuba light tracer vs the custom engine, side by side in one run.

Both engines walk the same tank (default: the paper's densest medium, a = 0.0003 /mm, b = 0.4611 /mm,
HG g = 0.9, 184 mm long, the default 1000 x 1000 mm cross-section, pencil beam; ``--hetero`` adds a
smooth 16^3 density grid with rho in [0.5, 1], so both engines delta-track). Each engine first runs a
small warm-up (kernel compilation is excluded), then ``--photons`` photons with the default tallies;
the printed numbers are real scattering events per wall-clock second and their ratio. Lengths in mm.

    .venv/bin/python benchmarks/mitsuba_throughput.py [--photons 200000] [--hetero] [--backend llvm]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import mspsf  # noqa: F401  (points Dr.Jit at a usable libLLVM before it is imported)
from mspsf.mc import simulate
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium, Tank


def _tank(hetero: bool, b: float) -> Tank:
    density = None
    if hetero:
        x, y, z = np.meshgrid(*(np.linspace(-1, 1, 16),) * 3, indexing="ij")
        density = DensityGrid(0.75 + 0.25 * np.cos(np.pi * x) * np.cos(np.pi * y) * np.cos(np.pi * z))
    return Tank(Medium(0.0003, b, HenyeyGreenstein(0.9)), length=184.0, density=density)


def measure(tank: Tank, photons: int, engine: str, backend: str | None) -> tuple[float, int, float]:
    """(seconds, events, events per second) of one run after a warm-up run."""
    simulate(tank, min(photons, 2000), seed=99, progress=False, engine=engine, backend=backend)
    start = time.perf_counter()
    result = simulate(tank, photons, seed=1, progress=False, engine=engine, backend=backend)
    seconds = time.perf_counter() - start
    return seconds, result.events, result.events / seconds


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photons", type=int, default=200_000)
    parser.add_argument("--b", type=float, default=0.4611, help="scattering coefficient (1/mm)")
    parser.add_argument("--hetero", action="store_true", help="use a 16^3 density grid")
    parser.add_argument("--backend", choices=["llvm", "cuda"], default=None)
    args = parser.parse_args(argv)
    tank = _tank(args.hetero, args.b)
    kind = "heterogeneous" if args.hetero else "homogeneous"
    print(f"tank: {kind}, b = {args.b} /mm, g = 0.9, length 184 mm; {args.photons} photons per engine")
    rows = {}
    for engine in ("custom", "mitsuba"):
        seconds, events, rate = measure(tank, args.photons, engine, args.backend)
        rows[engine] = rate
        print(f"{engine:>8}: {events:>12d} events in {seconds:8.2f} s = {rate:10.4g} events/s")
    print(f"ratio custom / mitsuba: {rows['custom'] / rows['mitsuba']:.2f}")


if __name__ == "__main__":
    main()
