"""How the transport solver's widths move when each order of its discretisation is doubled.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python studies/transport_convergence.py --only b0.2_g0.9

For each medium of :mod:`transport_media` and the width model's corners (:data:`CORNERS`) the widths
(smooth-core FWHM, rms radius, r50, r90) of the scattered fluence and of the filtered event density at
30-180 mm are computed with a base :class:`~mspsf.model.transport.TransportDiscretisation` (the
default, or with ``--chosen`` the one chosen from the medium, ``TransportDiscretisation.for_medium``)
and with each of its orders doubled alone (polar nodes, azimuthal modes (the cap and the law's modes at
every frequency: ``law_scale``), frequencies per decade, the highest frequency k_max, x nodes per bin,
the panels next to the axis (``axis``: twice ``axis_split``, the polar nodes doubled there only);
``--orders``), and with all doubled; the table prints the largest relative change of each statistic
over the distances, and the solve times. Lengths in mm.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np
from transport_media import ABSORPTION, DX, LENGTH, MAX_ANGLE, MEDIA

from mspsf.model.transport import TransportDiscretisation, transport_tallies
from mspsf.scene import HenyeyGreenstein, Medium
from mspsf.validate.radial import RADIAL_STATISTICS

DISTANCES = (30.0, 60.0, 90.0, 120.0, 150.0, 180.0)
STATISTICS = ("fwhm_smooth", "rms_radius", "r50", "r90")
CORNERS = {
    f"b{b:g}_g{g:g}": Medium(ABSORPTION, b, HenyeyGreenstein(g)) for b in (0.01, 1.0) for g in (0.5, 0.95)
}
"""The corners of the width model's grid (b 0.01-1 /mm, g 0.5-0.95)."""
ALL_MEDIA = MEDIA | CORNERS


def widths(
    medium, disc: TransportDiscretisation, r_max: float = 500.0, cache: Path | None = None
) -> tuple[np.ndarray, float]:
    """Widths (variable, statistic, distance) at DISTANCES (one 4 mm x bin each) and the solve's seconds.

    With ``cache`` (a JSON file) a solve already in it is read back with its seconds, a new one added."""
    key = repr((medium.to_dict(), dataclasses.asdict(disc), r_max))
    stored = json.loads(cache.read_text()) if cache is not None and cache.exists() else {}
    if key in stored:
        return np.array(stored[key]["widths"]), stored[key]["seconds"]
    r_edges = np.arange(0.0, r_max + 0.5)
    x_edges = np.sort(np.concatenate([np.asarray(DISTANCES) - DX / 2, np.asarray(DISTANCES) + DX / 2]))
    start = time.perf_counter()
    tallies = transport_tallies(medium, LENGTH, r_edges, x_edges, math.radians(MAX_ANGLE), disc)
    seconds = time.perf_counter() - start
    out = np.empty((2, len(STATISTICS), len(DISTANCES)))
    for v, variable in enumerate(("radial_fluence", "radial_slice")):
        profiles = getattr(tallies, variable)[1][:, ::2]  # the bins centred on DISTANCES
        for s, stat in enumerate(STATISTICS):
            for d in range(len(DISTANCES)):
                out[v, s, d] = RADIAL_STATISTICS[stat](r_edges, profiles[:, d]).value
    if cache is not None:
        stored = json.loads(cache.read_text()) if cache.exists() else {}
        stored[key] = {"widths": out.tolist(), "seconds": seconds}
        cache.write_text(json.dumps(stored))
    return out, seconds


def doubled(
    base: TransportDiscretisation, orders: list[str], every: bool
) -> dict[str, TransportDiscretisation]:
    """``base`` with each of ``orders`` doubled alone (and with all of them, if ``every``), by label."""
    variants = {
        "nodes x2": dataclasses.replace(base, nodes=2 * base.nodes),
        "modes x2": dataclasses.replace(base, modes=2 * base.modes, law_scale=2 * base.law_scale),
        "k x2": dataclasses.replace(
            base,
            k_per_decade=2 * base.k_per_decade,
            k_per_decade_high=2 * base.k_per_decade_high,
            psi_points=2 * base.psi_points,
        ),
        "kmax x2": dataclasses.replace(base, k_max=2 * base.k_max),
        "x x2": dataclasses.replace(base, x_nodes=2 * base.x_nodes),
        "axis x2": dataclasses.replace(base, axis_split=2 * base.axis_split),
    }
    variants = {label: disc for label, disc in variants.items() if label.split()[0] in orders}
    if every:
        variants["all x2"] = base.refined()
    return variants


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", choices=list(ALL_MEDIA), default=list(MEDIA))
    parser.add_argument("--nodes", type=int, default=TransportDiscretisation().nodes)
    parser.add_argument("--modes", type=int, default=TransportDiscretisation().modes)
    parser.add_argument("--k-per-decade", type=int, default=TransportDiscretisation().k_per_decade)
    parser.add_argument("--chosen", action="store_true", help="base: the discretisation chosen per medium")
    parser.add_argument(
        "--set",
        nargs="+",
        default=[],
        metavar="ORDER=N",
        help="base orders changed, e.g. modes=36 axis_split=3",
    )
    parser.add_argument("--cache", type=Path, help="JSON file of solved widths, read and extended")
    parser.add_argument("--all", action="store_true", help="also double every order at once")
    parser.add_argument(
        "--orders",
        nargs="*",
        choices=("nodes", "modes", "k", "kmax", "x", "axis"),
        default=["nodes", "modes", "k", "kmax", "x"],
    )
    args = parser.parse_args()
    fixed = TransportDiscretisation(nodes=args.nodes, modes=args.modes, k_per_decade=args.k_per_decade)
    for name in args.only:
        base = TransportDiscretisation.for_medium(ALL_MEDIA[name]) if args.chosen else fixed
        base = dataclasses.replace(base, **{k: int(v) for k, v in (item.split("=") for item in args.set)})
        ref, seconds = widths(ALL_MEDIA[name], base, cache=args.cache)
        print(f"\n{name}: base {base}, {seconds:.1f} s")
        for label, disc in doubled(base, args.orders, args.all).items():
            other, sec = widths(ALL_MEDIA[name], disc, cache=args.cache)
            change = np.abs(other / ref - 1.0)
            cells = []
            for v, variable in enumerate(("fluence", "slice")):
                for s, stat in enumerate(STATISTICS):
                    cells.append(f"{variable} {stat} {100 * np.nanmax(change[v, s]):.3f} %")
            print(f"  {label:<9} ({sec:6.1f} s): " + ", ".join(cells), flush=True)
        for v, variable in enumerate(("fluence", "slice")):
            print(
                f"  base widths {variable}: "
                + "; ".join(
                    f"{stat} " + " ".join(f"{w:.2f}" for w in ref[v, s]) for s, stat in enumerate(STATISTICS)
                )
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
