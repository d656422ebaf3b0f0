"""Polar panel layouts of the transport solver against a fine reference (docs/transport.md, Cost).

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python studies/transport_panels.py --only b0.2_g0.9

For each medium of :mod:`transport_media` the widths of :func:`transport_convergence.widths` (smooth-core
FWHM, rms radius, r50, r90 of both tallies at 30-180 mm) are computed with the reference layout (the
9 panels of at most 15 degrees, 0-5-10-15-22.5-33.75-48.75-63.75-78.75-90, with 8 nodes each; cached
in ``--cache``) and with each layout of :data:`LAYOUTS` (edges in degrees, nodes per panel); the
largest relative change of each statistic over the distances is printed with the solve's seconds.
The layouts replace the solver's grid for the run (the solver's own default is one of them).
"""

from __future__ import annotations

import argparse
import functools
import math
from pathlib import Path

import numpy as np
from transport_convergence import STATISTICS, widths
from transport_media import MEDIA

from mspsf.model import transport
from mspsf.model.transport import TransportDiscretisation
from mspsf.model.transport_angles import AngularGrid

FIFTEEN = (0, 5, 10, 15, 22.5, 33.75, 48.75, 63.75, 78.75, 90)
LAYOUTS = {
    "15-degree panels, 4 nodes (the default before)": (FIFTEEN, (4,) * 9),
    "5-15 one panel, then 15-degree panels, 4 nodes": (
        (0, 5, 15, 22.5, 33.75, 48.75, 63.75, 78.75, 90),
        (4,) * 8,
    ),
    "15-degree panels beyond 15, 4 nodes": ((0, 5, 15, 30, 45, 60, 75, 90), (4,) * 7),
    "12.5-degree panels beyond 15, 3 nodes on the cone": (
        (0, 5, 15, 27.5, 40, 52.5, 65, 77.5, 90),
        (3,) + (4,) * 7,
    ),
    "12.5-degree panels beyond 15, 4 nodes (the default now)": (
        (0, 5, 15, 27.5, 40, 52.5, 65, 77.5, 90),
        (4,) * 8,
    ),
}
REFERENCE = (FIFTEEN, (8,) * 9)


class _PanelGrid(AngularGrid):
    """An angular grid with its own node count per panel (``per_panel``)."""

    per_panel: tuple[int, ...] = ()

    @functools.cached_property
    def _rule(self) -> tuple[np.ndarray, np.ndarray]:
        theta, weight = [], []
        for n, lo, hi in zip(self.per_panel, self.panel_edges[:-1], self.panel_edges[1:], strict=True):
            t, w = np.polynomial.legendre.leggauss(n)
            th = lo + (t + 1.0) * (hi - lo) / 2.0
            theta.append(th)
            weight.append(w * (hi - lo) / 2.0 * np.sin(th))
        return np.concatenate(theta), np.concatenate(weight)


def _use(edges_deg: tuple[float, ...], per_panel: tuple[int, ...]) -> None:
    """Make the solver's slabs use this layout (until the next call)."""

    def grid(slab: transport._Slab) -> AngularGrid:
        g = _PanelGrid(tuple(math.radians(e) for e in edges_deg), 1)
        object.__setattr__(g, "per_panel", per_panel)
        return g

    prop = functools.cached_property(grid)
    prop.__set_name__(transport._Slab, "grid")
    transport._Slab.grid = prop


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--only", nargs="+", choices=list(MEDIA), default=["b0.2_g0.9", "b0.4611_g0.9", "b0.05_g0.5"]
    )
    parser.add_argument("--layouts", nargs="+", choices=list(LAYOUTS), default=list(LAYOUTS))
    parser.add_argument(
        "--cache", default="studies/store/transport_panels", help="folder of the reference widths"
    )
    args = parser.parse_args()
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    for name in args.only:
        path = cache / f"reference_{name}.npy"
        if path.exists():
            ref = np.load(path)
            print(f"{name}: reference from {path}", flush=True)
        else:
            _use(*REFERENCE)
            ref, seconds = widths(MEDIA[name], TransportDiscretisation())
            np.save(path, ref)
            print(f"{name}: reference {seconds:.1f} s", flush=True)
        for label in args.layouts:
            edges, nodes = LAYOUTS[label]
            _use(edges, nodes)
            other, seconds = widths(MEDIA[name], TransportDiscretisation())
            change = 100 * np.abs(other / ref - 1.0)
            cells = [
                f"{variable} {stat} {np.nanmax(change[v, s]):.3f} %"
                for v, variable in enumerate(("fluence", "events"))
                for s, stat in enumerate(STATISTICS)
            ]
            print(f"  {label} ({sum(nodes)} nodes, {seconds:.1f} s): " + ", ".join(cells), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
