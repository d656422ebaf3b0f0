"""The core-FWHM model (mspsf.model.core_profile, mspsf.validate.core_width): table and held-out check.

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python studies/width_model_core.py --write

The smooth-core FWHM (:func:`mspsf.validate.radial.fwhm_smooth`) of the scattered fluence and of the
filtered event density jumps where a narrow once-scattered core on the axis gives way to the halo of
the light scattered twice or more (docs/transport.md), so no surface in (b, g, x) holds it. The model
applies the statistic to a modelled profile instead: the exact once-scattered part plus the halo
(scattered minus once-scattered) of the transport solution, tabulated on the ``fit`` media of
``studies/width_model_grid.py`` (run it first) and interpolated. Printed per tally:

* ``oracle``: each fit medium's own halo through the table's radii (no interpolation in the medium):
  the error of the radial table alone;
* ``model``: :func:`mspsf.validate.core_width.core_fwhm` (the interpolated table) against the solver's
  FWHM on the ``held_out`` media: how many lie within 5 %, the worst, and each miss.

``--write`` stores the table in ``mspsf/model/core_halo_table.npz``; ``--mc`` also checks the model
against the Monte Carlo's core FWHMs of the cross-check media (``--photons`` from the store, 95 %
jackknife intervals widened by 5 %: ``studies/width_model_fit.py``'s check). Lengths in mm.
"""

from __future__ import annotations

import argparse

import numpy as np
from width_model_fit import against_mc
from width_model_grid import (
    DENSE_B,
    DENSE_G,
    DISTANCES,
    FIT_B,
    FIT_G,
    HELD_OUT_SEEDS,
    R_EDGES,
    STATISTICS,
    load,
)

from mspsf.model.core_profile import TABLE_FILE, halo_values, profile_from_halo
from mspsf.validate.core_width import QUANTITIES, core_fwhm
from mspsf.validate.radial import fwhm_smooth

TOLERANCE = 0.05
FWHM = STATISTICS.index("fwhm_smooth")
GRIDS = {"fit": (FIT_B, FIT_G), "dense": (DENSE_B, DENSE_G)}
"""The sets of studies/width_model_grid.py the table can be made of: their b (1/mm) and g."""


def halo_table(profiles: np.ndarray, single: np.ndarray) -> np.ndarray:
    """ln halo at the table's radii, (media, variable, distance, radius)."""
    n, nv, nd, _ = profiles.shape
    return np.stack(
        [halo_values(profiles[i, v, d] - single[i, v, d]) for i, v, d in np.ndindex(n, nv, nd)]
    ).reshape(n, nv, nd, -1)


def report(label: str, media: np.ndarray, model: np.ndarray, truth: np.ndarray) -> None:
    """Per tally: how many FWHMs lie within 5 %, the rms, and each miss."""
    for v, name in enumerate(QUANTITIES):
        rel = model[:, v] / truth[:, v] - 1.0
        resolved = np.isfinite(truth[:, v])
        ok = resolved & np.isfinite(rel) & (np.abs(rel) <= TOLERANCE)
        both = resolved & np.isfinite(rel)
        print(
            f"{label:>7} {name:<13}: {int(ok.sum())}/{int(resolved.sum())} resolved FWHMs within 5 % "
            f"({int((~resolved).sum())} unresolved in the solution, of which "
            f"{int((~resolved & np.isfinite(model[:, v])).sum())} resolved in the model; "
            f"{int((resolved & ~np.isfinite(rel)).sum())} unresolved in the model only), "
            f"rms of the rest {100 * np.sqrt(np.mean(rel[both & ok] ** 2)):.2f} %"
        )
        for i, d in zip(*np.nonzero(resolved & ~ok), strict=True):
            b, g = media[i]
            print(
                f"          miss b {b:.4f} g {g:.3f} x {DISTANCES[d]:.0f}: model {model[i, v, d]:.2f} "
                f"solution {truth[i, v, d]:.2f} mm ({100 * rel[i, d]:+.1f} %)"
            )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="store the fit set's table for the package")
    parser.add_argument("--oracle", action="store_true", help="also the radial table alone on the fit set")
    parser.add_argument("--mc", action="store_true", help="also against the cross-check's Monte Carlo")
    parser.add_argument("--photons", type=float, default=1e7, help="the Monte Carlo's photons (--mc)")
    parser.add_argument("--table-set", choices=tuple(GRIDS), default="dense", help="the table's media")
    parser.add_argument(
        "--held-out", choices=tuple(HELD_OUT_SEEDS), default="held_out", help="the held-out draw checked"
    )
    args = parser.parse_args()
    fit_b, fit_g = GRIDS[args.table_set]
    fit_media, fit_profiles = load(args.table_set, field="profiles")
    _, fit_single = load(args.table_set, field="single")
    _, fit_widths = load(args.table_set)
    print(f"table set {args.table_set}: {fit_media.shape[0]} media")
    table = halo_table(fit_profiles, fit_single)
    if args.oracle:
        oracle = np.array(
            [
                fwhm_smooth(R_EDGES, profile_from_halo(fit_single[i, v, d], table[i, v, d])).value
                for i, v, d in np.ndindex(table.shape[:3])
            ]
        ).reshape(table.shape[:3])
        report("oracle", fit_media, oracle, fit_widths[:, :, FWHM])
    if args.write:
        if fit_media.shape[0] != len(fit_b) * len(fit_g):
            raise SystemExit(f"the {args.table_set} set is incomplete: run studies/width_model_grid.py")
        grid = table.reshape(len(fit_b), len(fit_g), *table.shape[1:])  # (b, g, variable, distance, r)
        np.savez_compressed(
            TABLE_FILE,
            scattering=np.asarray(fit_b),
            g=np.asarray(fit_g)[::-1],
            distance=np.asarray(DISTANCES),
            ln_halo=np.moveaxis(grid, 3, 2)[:, ::-1].astype(np.float32),
        )
        print(f"wrote {TABLE_FILE}")
    held_media, held_widths = load(args.held_out)
    if held_media.size and TABLE_FILE.exists():
        model = np.array(
            [core_fwhm(q, b, g, x) for b, g in held_media for q in QUANTITIES for x in DISTANCES]
        ).reshape(held_media.shape[0], len(QUANTITIES), len(DISTANCES))
        print(f"held-out: {held_media.shape[0]} media")
        report("model", held_media, model, held_widths[:, :, FWHM])
    if args.mc:
        against_mc(
            {
                q: (v, "fwhm_smooth", lambda b, g, x, q=q: core_fwhm(q, b, g, x))
                for q, v in QUANTITIES.items()
            },
            int(args.photons),
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
