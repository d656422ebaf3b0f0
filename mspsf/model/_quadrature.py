"""A fixed composite Gauss-Legendre rule over the scattering angle [0, pi] (private).

Integrands here are ``f(theta) * P(cos(s * theta))`` with ``f`` entire and ``0 < s <= 1``. For
Henyey-Greenstein with parameter ``g`` the pdf's only singularities are the zeros of
``1 + g^2 - 2 g cos(phi)``, at ``phi = +-i w`` (``g > 0``) or ``phi = pi +- i w`` (``g < 0``)
with ``w = -ln|g|`` (because ``cosh(ln(1/g)) = (1 + g^2) / (2 g)``). After the substitution
``phi = s theta`` they lie at least ``w`` away from the end ``theta = 0`` (``theta = pi``).

The rule therefore grades its panels geometrically towards the end where the peak is: panel
ends at ``pi / 4^k`` from that end, k = 1, 2, ... down to the first one below ``w / 4``, with a
:data:`ORDER`-point Gauss-Legendre rule in every panel. Each panel ``[e, 4 e]`` then sees the
nearest singularity at least 1.5 half-widths beyond its ends (Bernstein-ellipse parameter >= 3), and
the first panel ``[0, e <= w/4]`` much further, so the error of every panel is below
``3**(-2 * ORDER)`` of its share: machine precision for ``ORDER = 20`` and any ``s`` in (0, 1].
HG g = 0.999 (w = 1e-3) gets 8 panels, 160 nodes; g = 0.9 gets 5 panels, 100 nodes.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from mspsf.scene import HenyeyGreenstein, PhaseFunction

ORDER = 20  # Gauss-Legendre points per panel
GRADING = 4.0  # ratio of successive panel ends towards a peak


def peak_width(phase: PhaseFunction) -> float:
    """Distance of the pdf's nearest complex singularity from its peak, in rad (inf if none)."""
    if isinstance(phase, HenyeyGreenstein) and phase.g != 0.0:
        return -math.log(abs(phase.g))
    return math.inf


def _graded(width: float) -> list[float]:
    """Panel ends (distances from the peak) pi/4, pi/16, ... down to the first one <= width / 4."""
    ends = [math.pi / GRADING]
    while ends[-1] > width / GRADING:
        ends.append(ends[-1] / GRADING)
    return ends


@lru_cache(maxsize=64)
def angle_rule(phase: PhaseFunction) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Nodes and weights of the composite rule on [0, pi] suited to ``phase`` (read-only arrays)."""
    breaks = {0.0, math.pi}
    width = peak_width(phase)
    if math.isfinite(width):
        ends = _graded(width)
        if phase.mean_cosine > 0:
            breaks.update(ends)
        else:
            breaks.update(math.pi - e for e in ends)
    edges = np.array(sorted(breaks))
    x, w = np.polynomial.legendre.leggauss(ORDER)
    half = np.diff(edges)[:, None] / 2
    centre = (edges[:-1] + edges[1:])[:, None] / 2
    nodes = (centre + half * x).ravel()
    weights = (half * w).ravel()
    nodes.setflags(write=False)
    weights.setflags(write=False)
    return nodes, weights
