"""Transport-solver widths on a grid of media, cached on disk, for the width model (docs/transport.md).

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python studies/width_model_grid.py

Media: HG g and scattering b (1/mm) at the tank's absorption (0.0003 /mm) and length (184 mm), in four
sets: ``fit`` (a regular grid, log-spaced b 0.01-1 /mm times g 0.5-0.95), ``dense`` (a finer one for the
core-FWHM model: 25 b times 10 g log-spaced in 1 - g), ``held_out`` and ``held_out_2`` (``HELD_OUT``
media each, drawn uniformly in log b and in g with the seeds ``HELD_OUT_SEEDS``, themselves drawn at
random). For each medium the solver (polar nodes ``grid_nodes``) gives the scattered fluence and the
filtered event density on the Monte Carlo's 1 mm annuli to 500 mm and its 4 mm x bins around 30, 60, ...,
180 mm; the widths (smooth-core FWHM, rms radius, r50, r90) of the 12 mm window-averaged profiles are
stored in ``studies/store/width_model/`` (gitignored), one ``.npz`` per medium, and skipped when present,
beside the profiles themselves (``profiles``: scattered, ``single``: its exact once-scattered part;
(variable, distance, annulus), for the core-FWHM model). Lengths in mm.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from transport_media import ABSORPTION, DX, LENGTH, MAX_ANGLE

from mspsf.model.transport import (
    SOLVER_REVISION,
    TransportDiscretisation,
    forward_peak_nodes,
    transport_tallies,
)
from mspsf.scene import HenyeyGreenstein, Medium
from mspsf.validate.radial import RADIAL_STATISTICS
from mspsf.validate.radial_profiles import radial_profiles

CACHE = Path(__file__).resolve().parent / "store" / "width_model"
DISTANCES = (30.0, 60.0, 90.0, 120.0, 150.0, 180.0)
STATISTICS = ("fwhm_smooth", "rms_radius", "r50", "r90")
VARIABLES = ("radial_fluence", "radial_slice")
R_EDGES = np.arange(0.0, 501.0)
FIT_B = tuple(float(b) for b in np.geomspace(0.01, 1.0, 7))
FIT_G = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95)
DENSE_B = tuple(float(b) for b in np.geomspace(0.01, 1.0, 25))
DENSE_G = tuple(float(1.0 - v) for v in np.geomspace(0.5, 0.05, 10))
HELD_OUT = 110
HELD_OUT_SEEDS = {"held_out": 79284636, "held_out_2": 613352715}
"""Each drawn once from os.urandom (not chosen); the second after the core-FWHM table was last refined
(its 25 b), whose choice had seen the first draw's misses."""
SETS = ("fit", "dense", *HELD_OUT_SEEDS)
GRID_NODES = 3
"""Polar nodes per panel up to g = 0.9: 3 instead of the default 4 (2.4x cheaper); its widths against the
default's: docs/transport.md (``--nodes 4`` recomputes a set with the default). Above g = 0.9 the
solver's own choice (:func:`~mspsf.model.transport.forward_peak_nodes`: 5-8), since 3 nodes put the
filtered events' core FWHM at b 0.0316, g 0.95 16 % above 8 nodes' (6.04 against 5.21 mm at 120 mm)."""


def grid_nodes(g: float, nodes: int = GRID_NODES) -> int:
    """Polar nodes per panel of the grid's solve of a medium of HG ``g`` (``nodes`` up to g = 0.9)."""
    return max(nodes, forward_peak_nodes(g))


def media(which: str) -> list[tuple[float, float]]:
    """(b in 1/mm, g) of the ``fit`` or ``dense`` grid or of a held-out draw (:data:`HELD_OUT_SEEDS`)."""
    if which == "fit":
        return [(b, g) for b in FIT_B for g in FIT_G]
    if which == "dense":
        return [(b, g) for b in DENSE_B for g in DENSE_G]
    if which in HELD_OUT_SEEDS:
        rng = np.random.default_rng(HELD_OUT_SEEDS[which])
        b = np.exp(rng.uniform(math.log(0.01), math.log(1.0), HELD_OUT))
        g = rng.uniform(0.5, 0.95, HELD_OUT)
        return [(float(bb), float(gg)) for bb, gg in zip(b, g, strict=True)]
    raise ValueError(f"which = {which!r} is not valid; valid: {', '.join(SETS)}")


def x_edges() -> np.ndarray:
    """The Monte Carlo's 4 mm x edges within 8 mm of each distance (the gaps between are single bins)."""
    edges = np.arange(0.0, LENGTH + DX / 2, DX)
    near = np.zeros(edges.size, bool)
    for d in DISTANCES:
        near |= np.abs(edges - d) <= 2 * DX
    return edges[near]


def widths(b: float, g: float, nodes: int = GRID_NODES) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Widths (variable, statistic, distance) in mm of one medium, its scattered profiles and their
    once-scattered parts (variable, distance, annulus), and the solve's seconds (polar nodes:
    :func:`grid_nodes`)."""
    disc = TransportDiscretisation(nodes=grid_nodes(g, nodes))
    start = time.perf_counter()
    edges = x_edges()
    medium = Medium(ABSORPTION, b, HenyeyGreenstein(g))
    tallies = transport_tallies(medium, LENGTH, R_EDGES, edges, math.radians(MAX_ANGLE), disc)
    seconds = time.perf_counter() - start
    centres = 0.5 * (edges[1:] + edges[:-1])
    out = np.empty((len(VARIABLES), len(STATISTICS), len(DISTANCES)))
    profiles = np.empty((len(VARIABLES), len(DISTANCES), R_EDGES.size - 1))
    single = np.empty_like(profiles)
    for v, variable in enumerate(VARIABLES):
        profiles[v] = radial_profiles(getattr(tallies, variable), centres, DISTANCES, window=3 * DX)
        once = getattr(tallies, variable.replace("radial", "single"))
        single[v] = radial_profiles(np.stack([np.zeros_like(once), once]), centres, DISTANCES, window=3 * DX)
        for s, stat in enumerate(STATISTICS):
            out[v, s] = [RADIAL_STATISTICS[stat](R_EDGES, p).value for p in profiles[v]]
    return out, profiles, single, seconds


def cache_path(b: float, g: float, nodes: int = GRID_NODES) -> Path:
    """The cached solution of one medium (polar nodes: :func:`grid_nodes`), for this
    :data:`SOLVER_REVISION` (older ones are not read)."""
    return CACHE / f"b{b:.6f}_g{g:.6f}_n{grid_nodes(g, nodes)}_r{SOLVER_REVISION}.npz"


def load(which: str, nodes: int = GRID_NODES, field: str = "widths") -> tuple[np.ndarray, np.ndarray]:
    """``(media (n, 2): b, g; values (n, ...))`` of the cached media of a set (those not computed yet
    left out): ``field`` ``widths`` (variable, statistic, distance), ``profiles`` or ``single``
    (variable, distance, annulus)."""
    rows, values = [], []
    for b, g in media(which):
        path = cache_path(b, g, nodes)
        if path.exists():
            rows.append((b, g))
            with np.load(path) as data:
                values.append(data[field])
    return np.asarray(rows), np.asarray(values)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", nargs="+", choices=SETS, default=["fit", "held_out"])
    parser.add_argument("--nodes", type=int, default=GRID_NODES, help="polar nodes per panel up to g = 0.9")
    parser.add_argument("--limit", type=int, default=None, help="at most this many media per set")
    args = parser.parse_args()
    CACHE.mkdir(parents=True, exist_ok=True)
    for which in args.sets:
        for b, g in media(which)[: args.limit]:
            path = cache_path(b, g, args.nodes)
            if path.exists():
                continue
            values, profiles, single, seconds = widths(b, g, args.nodes)
            np.savez(path, widths=values, profiles=profiles, single=single, seconds=seconds)
            print(f"{which} b {b:.4f} g {g:.3f}: {seconds:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
