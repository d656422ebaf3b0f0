"""The transport solver against the Monte Carlo, bin by bin and for the widths (docs/transport.md).

    OMP_NUM_THREADS=1 .venv/bin/python studies/transport_crosscheck.py --photons 1e8

For each medium of :mod:`transport_media` (Monte Carlo from the store, run there first) and each
distance the script compares, on the Monte Carlo's own (annulus, x) bins, the scattered fluence
(``radial_fluence``, order 1) and the direction-filtered event density (``radial_slice``, order 1):

* per bin of the distance's x window with at least ``1e-4`` of the profile's peak: the relative
  difference and whether it is within 2 % or within the Monte Carlo's 95 % interval (Student t over
  the 8 batches), whichever is wider;
* the widths (smooth-core FWHM, rms radius, r50, r90) of the window-averaged profiles, the Monte
  Carlo's with delete-one jackknife 95 % intervals (:func:`mspsf.validate.radial.radial_width_table`).

Lengths in mm.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy import stats
from transport_media import MAX_ANGLE, MEDIA, WIDTH, mc_dataset

from mspsf.model.transport import TransportDiscretisation, transport_tallies
from mspsf.scene import Medium
from mspsf.validate.radial import RADIAL_STATISTICS, radial_width_table
from mspsf.validate.radial_profiles import radial_profiles

DISTANCES = (30.0, 60.0, 90.0, 120.0, 150.0, 180.0)
STATISTICS = ("fwhm_smooth", "rms_radius", "r50", "r90")
VARIABLES = ("radial_fluence", "radial_slice")
FLOOR = 1e-4
BIN_TOLERANCE = 0.02
INNER = 300.0
"""Outer radius (mm) of the bins counted apart: beyond it the default tank's walls (at 500 mm) take
light that the laterally infinite slab keeps (the Monte Carlo of a 3000 mm tank shows it)."""


def window_columns(x: np.ndarray, distances) -> np.ndarray:
    """Indices of the x bins that :func:`radial_profiles` averages for any of ``distances``."""
    dx = float(np.median(np.diff(x)))
    keep = np.zeros(x.size, bool)
    for d in distances:
        keep |= np.abs(x - d) <= 1.5 * dx + 1e-9 * dx
    return np.flatnonzero(keep)


def compare_medium(
    name: str,
    photons: int,
    disc: TransportDiscretisation | None,
    r_limit: float,
    width: float = WIDTH,
    b_factor: float = 1.0,
) -> list[dict]:
    """Rows (one per variable and distance) of bin and width comparisons for one medium; the solver
    gets the medium's b times ``b_factor`` (1: the same medium; else a deliberately wrong one) and
    ``disc`` (None: the one chosen for the medium)."""
    medium = MEDIA[name]
    ds = mc_dataset(medium, photons, width)
    solver_medium = Medium(medium.absorption, b_factor * medium.scattering, medium.phase)
    x = ds["x"].values
    dx = float(ds.attrs.get("dx_mm", np.median(np.diff(x))))
    cols = window_columns(x, DISTANCES)
    nr = round(r_limit / float(ds.attrs["dr_mm"]))
    r_edges = np.arange(nr + 1) * float(ds.attrs["dr_mm"])
    start = time.perf_counter()
    rows = []
    x_edges_all = np.concatenate([x - dx / 2, [x[-1] + dx / 2]])
    tallies = transport_tallies(
        solver_medium,
        float(x_edges_all[-1]),
        r_edges,
        x_edges_all[min(cols) : max(cols) + 2],
        math.radians(MAX_ANGLE),
        disc,
    )
    seconds = time.perf_counter() - start
    sub = np.arange(min(cols), max(cols) + 1)
    for variable in VARIABLES:
        mc = ds[variable].transpose("batch", "order", "r", "x").values[:, :, :nr, sub]
        model = getattr(tallies, variable)
        mc_prof = radial_profiles(mc, x[sub], DISTANCES, orders="scattered")  # (batch, d, r)
        tr_prof = radial_profiles(model, x[sub], DISTANCES, orders="scattered")  # (d, r)
        batches = mc.shape[0]
        t95 = stats.t.ppf(0.975, batches - 1)
        for i, d in enumerate(DISTANCES):
            window = np.flatnonzero(np.abs(x[sub] - d) <= 1.5 * dx + 1e-9 * dx)
            mc_bins = mc[:, 1][..., window]  # (batch, r, w)
            mean = mc_bins.mean(axis=0)
            half = t95 * mc_bins.std(axis=0, ddof=1) / math.sqrt(batches)
            tr_bins = model[1][:, window]
            peak = mean.max(axis=0, keepdims=True)
            used = mean >= FLOOR * peak
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = (tr_bins - mean) / mean
                allowed = np.maximum(BIN_TOLERANCE, half / mean)
            ok = np.abs(rel) <= allowed
            inner = used & (r_edges[:-1, None] < INNER)
            worst = np.unravel_index(np.argmax(np.where(used, np.abs(rel), 0.0)), rel.shape)
            row = {
                "medium": name,
                "variable": variable,
                "x": d,
                "bins": int(used.sum()),
                "bins_ok": int((ok & used).sum()),
                "inner": int(inner.sum()),
                "inner_ok": int((ok & inner).sum()),
                "worst_rel": float(np.max(np.where(used, np.abs(rel), 0.0))),
                "median_rel": float(np.median(rel[used])),
                "worst_r": float(r_edges[worst[0]]),
            }
            table = radial_width_table(r_edges, mc_prof[:, i], statistics=STATISTICS)
            for stat in STATISTICS:
                est = table[stat]
                value = RADIAL_STATISTICS[stat](r_edges, tr_prof[i]).value
                row[stat] = (value, est.value, est.low, est.high)
            rows.append(row)
    for row in rows:
        row["seconds"] = seconds
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photons", type=float, default=1e8)
    parser.add_argument("--only", nargs="+", choices=list(MEDIA), default=list(MEDIA))
    parser.add_argument("--nodes", type=int, default=TransportDiscretisation().nodes)
    parser.add_argument("--modes", type=int, default=TransportDiscretisation().modes)
    parser.add_argument("--k-per-decade", type=int, default=TransportDiscretisation().k_per_decade)
    parser.add_argument("--chosen", action="store_true", help="the discretisation chosen per medium")
    parser.add_argument("--r-limit", type=float, default=500.0, help="outer radius of the comparison, mm")
    parser.add_argument("--width", type=float, default=WIDTH, help="the Monte Carlo tank's width, mm")
    parser.add_argument(
        "--b-factor", type=float, default=1.0, help="solver's b / the Monte Carlo's (a check)"
    )
    args = parser.parse_args()
    disc = None if args.chosen else TransportDiscretisation(args.nodes, args.modes, args.k_per_decade)
    label = disc or "chosen per medium (for_medium)"
    print(f"discretisation: {label}; photons per medium {args.photons:.3g} (8 batches), tank {args.width} mm")
    for name in args.only:
        rows = compare_medium(name, int(args.photons), disc, args.r_limit, args.width, args.b_factor)
        print(f"\n{name}: solver {rows[0]['seconds']:.1f} s")
        for row in rows:
            widths = "  ".join(
                f"{s} {v[0]:.3f} vs {v[1]:.3f} [{v[2]:.3f}, {v[3]:.3f}] ({100 * (v[0] / v[1] - 1):+.2f} %)"
                for s, v in ((s, row[s]) for s in STATISTICS)
            )
            print(
                f"  {row['variable']:<15} x={row['x']:5.0f}: bins ok {row['bins_ok']}/{row['bins']} "
                f"(r < {INNER:.0f} mm: {row['inner_ok']}/{row['inner']}), "
                f"median {100 * row['median_rel']:+.2f} %, worst {100 * row['worst_rel']:.1f} % "
                f"at r={row['worst_r']:.0f}"
                f"\n      {widths}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
