"""How wide must the tank be? FWHM of the cross-sections for the default and the doubled cross-section.

For each b of the validation (a = 0.0003 /mm, HG g = 0.9, length 184 mm) the engine runs in a tank
of the given width = height and in one twice as wide and high; the FWHM of the z profile of the
``slice`` tally (max_angle 5 deg, |y| < 1 mm, x bins of 1 mm averaged over +-``--window`` mm, z bins
of ``--dz`` mm: the slice of the dense media is too sparse for 1 mm z bins) and of the scattered
fluence is measured at x = 60, 120, 180 mm by linear interpolation at half maximum. Each FWHM is the
mean over ``--seeds`` runs, with its standard error. Two comparisons: the doubled tank with the
same seeds (common random numbers: the photons are the same until one passes the smaller tank's
wall, so the difference is resolved far below the statistical error of either) and with
independent seeds (the difference against the combined standard error). The result chose
``mspsf.scene.DEFAULT_TANK_WIDTH`` / ``DEFAULT_TANK_HEIGHT`` (see the Tank docstring).

    .venv/bin/python benchmarks/tank_size.py [--size 1000] [--photons 2e7] [--seeds 4]
"""

from __future__ import annotations

import argparse

import numpy as np

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.scene import HenyeyGreenstein, Medium, Tank

DISTANCES = (60.0, 120.0, 180.0)
SCATTERING = (0.05, 0.1, 0.2, 0.4611)


def fwhm(z: np.ndarray, profile: np.ndarray) -> float:
    """Full width at half maximum of a single-peaked profile, by linear interpolation (mm)."""
    peak = int(np.argmax(profile))
    half = profile[peak] / 2
    if not half > 0:
        return float("nan")
    right = peak
    while right + 1 < len(profile) and profile[right + 1] >= half:
        right += 1
    left = peak
    while left - 1 >= 0 and profile[left - 1] >= half:
        left -= 1
    if right + 1 >= len(profile) or left - 1 < 0:
        return float("nan")
    zr = z[right] + (z[right + 1] - z[right]) * (profile[right] - half) / (
        profile[right] - profile[right + 1]
    )
    zl = z[left] - (z[left] - z[left - 1]) * (profile[left] - half) / (profile[left] - profile[left - 1])
    return float(zr - zl)


def widths(result, window: int = 2) -> dict[str, list[float]]:
    """FWHM of the slice and scattered-fluence z profiles at DISTANCES (x window of +-window bins)."""
    x, z = result.x, result.z
    out: dict[str, list[float]] = {"slice": [], "fluence_scattered": []}
    for distance in DISTANCES:
        i = int(np.argmin(np.abs(x - distance)))
        cols = slice(max(0, i - window), i + window + 1)
        out["slice"].append(fwhm(z, result.slice[:, cols].mean(axis=1)))
        out["fluence_scattered"].append(fwhm(z, result.fluence.scattered[:, cols].mean(axis=1)))
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=float, default=1000.0, help="width = height of the tank (mm)")
    parser.add_argument("--photons", type=float, default=2e7, help="photons per tank and b (all seeds)")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--scattering", type=float, nargs="*", default=list(SCATTERING))
    parser.add_argument("--dz", type=float, default=5.0, help="z bin width for the profiles (mm)")
    parser.add_argument("--window", type=int, default=5, help="x half-window (1 mm bins)")
    args = parser.parse_args(argv)
    per_seed = int(args.photons) // args.seeds
    grid = TallyGrid(dz=args.dz)
    print(
        f"{per_seed * args.seeds:.3g} photons per tank and b; "
        f"FWHM in mm (mean +- s.e. over {args.seeds} seeds)"
    )
    for b in args.scattering:
        medium = Medium(0.0003, b, HenyeyGreenstein(0.9))
        table = {}
        for label, size, first in (
            ("default", args.size, 0),
            ("doubled, same seeds", 2 * args.size, 0),
            ("doubled, other seeds", 2 * args.size, 1000),
        ):
            tank = Tank(medium, width=size, height=size)
            runs = []
            for seed in range(first, first + args.seeds):
                r = simulate(
                    tank,
                    per_seed,
                    seed=seed,
                    tallies=["slice", "fluence", "escape"],
                    grid=grid,
                    progress=False,
                )
                runs.append(widths(r, args.window))
            lateral = sum(r.escaped[f] for f in ("y-", "y+", "z-", "z+"))
            table[label] = {k: np.array([run[k] for run in runs]) for k in runs[0]}
            print(
                f"b = {b}: {label} {size:.0f} mm, {r.events_per_photon:.1f} events/photon, "
                f"lateral escape {lateral:.2e}, {r.seconds:.1f} s per seed"
            )
        for key in ("slice", "fluence_scattered"):
            for j, distance in enumerate(DISTANCES):
                small = table["default"][key][:, j]
                same = table["doubled, same seeds"][key][:, j]
                other = table["doubled, other seeds"][key][:, j]
                ms, es = small.mean(), small.std(ddof=1) / np.sqrt(len(small))
                mo, eo = other.mean(), other.std(ddof=1) / np.sqrt(len(other))
                crn = (same - small) / small * 100
                crn_error = crn.std(ddof=1) / np.sqrt(len(crn))
                change = (mo - ms) / ms * 100
                error = np.hypot(es / ms, eo / mo) * 100
                print(
                    f"  {key:18s} x = {distance:5.0f}: {ms:8.2f} +- {es:5.2f} mm; doubled (same seeds) "
                    f"{crn.mean():+6.3f} % +- {crn_error:5.3f} %; "
                    f"doubled (other seeds) {mo:8.2f} +- {eo:5.2f} mm,"
                    f" {change:+6.2f} % +- {error:4.2f} %"
                )


if __name__ == "__main__":
    main()
