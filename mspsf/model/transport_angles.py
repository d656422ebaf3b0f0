"""Directions and the phase function's azimuthal modes for the slab transport solver (numpy).

The solver (:mod:`mspsf.model.transport`) describes a direction by its cosine ``mu`` with the beam
axis +x and its azimuth ``phi`` about it. In ``mu`` it uses discrete ordinates: a composite
Gauss-Legendre rule in the polar angle ``theta`` on panels of the forward hemisphere, mirrored onto the
backward one, so that the direction filter's cone ``theta <= max_angle`` is a union of whole panels and
its integral is a sum over nodes. In ``phi`` it uses cosine modes ``cos(m phi)``, m = 0..modes (the
problem is even in phi). The scattering operator is diagonal in m:

    int p(Omega . Omega') L(Omega') dOmega'  ->  2 pi sum_j w_j p_m(mu_i, mu_j) L_m(mu_j),

    p_m(mu, mu') = (1 / pi) int_0^pi p(mu mu' + s s' cos psi) cos(m psi) dpsi,   s = sqrt(1 - mu^2),

computed by the trapezoid rule in psi (spectrally accurate for a smooth periodic integrand). The kernel
is scaled symmetrically, ``p_m(mu_i, mu_j) -> f_i f_j p_m(mu_i, mu_j)`` in every mode, with ``f`` such
that ``2 pi sum_j w_j p_0(mu_i, mu_j) = 1`` for every i: by the kernel's symmetry every direction then
also scatters out exactly the energy it receives, so the discrete system conserves energy (a scaling
of the rows alone left column sums 1 -+ 0.011 on the default grid at g = 0.9 and lost 0.4 % of a
beam's energy in a 184 mm slab at b = 0.2 /mm). Modes 0 and 1 alone carry the mean cosine
(``cos Theta = mu mu' + s s' cos psi``), so truncating the azimuthal modes keeps the transport mean free
path. Angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from mspsf.model._validation import check_phase
from mspsf.scene import PhaseFunction

__all__ = ["AngularGrid", "azimuthal_kernel"]


@dataclass(frozen=True)
class AngularGrid:
    """Discrete directions in ``mu``: a Gauss-Legendre rule of ``nodes`` points on each panel.

    ``panel_edges`` are polar angles (rad) from 0 to pi/2 of the forward hemisphere; the backward
    hemisphere mirrors them. ``mu`` (forward nodes, descending from near 1) and ``weights`` integrate
    ``f(mu) dmu`` over [0, 1]: ``sum(weights) = 1``.
    """

    panel_edges: tuple[float, ...]
    nodes: int

    def __post_init__(self) -> None:
        edges = np.asarray(self.panel_edges, dtype=np.float64)
        if edges.ndim != 1 or edges.size < 2 or edges[0] != 0.0 or abs(edges[-1] - math.pi / 2) > 1e-12:
            raise ValueError(
                f"panel_edges = {self.panel_edges!r} is not valid; expected increasing polar angles from "
                "0 to pi/2 rad"
            )
        if np.any(np.diff(edges) <= 0):
            raise ValueError(f"panel_edges = {self.panel_edges!r} is not strictly increasing")
        if not (isinstance(self.nodes, int) and 1 <= self.nodes <= 64):
            raise ValueError(f"nodes = {self.nodes!r} is not valid; valid range: integers 1 to 64")

    @cached_property
    def _rule(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        t, w = np.polynomial.legendre.leggauss(self.nodes)
        theta, weight = [], []
        for lo, hi in zip(self.panel_edges[:-1], self.panel_edges[1:], strict=True):
            th = lo + (t + 1.0) * (hi - lo) / 2.0
            theta.append(th)
            weight.append(w * (hi - lo) / 2.0 * np.sin(th))
        return np.concatenate(theta), np.concatenate(weight)

    @property
    def theta(self) -> NDArray[np.float64]:
        """Polar angles of the forward nodes (rad), increasing."""
        return self._rule[0]

    @property
    def mu(self) -> NDArray[np.float64]:
        """Cosines of the forward nodes."""
        return np.cos(self._rule[0])

    @property
    def weights(self) -> NDArray[np.float64]:
        """Weights of ``f(mu) dmu`` on [0, 1] (the rule's weights times sin(theta))."""
        return self._rule[1]

    def cone(self, max_angle: float) -> NDArray[np.bool_]:
        """The forward nodes inside ``theta <= max_angle`` (rad); ``max_angle`` must be a panel edge."""
        if not any(abs(max_angle - e) < 1e-12 for e in self.panel_edges):
            raise ValueError(
                f"max_angle = {max_angle!r} rad is not a panel edge of the angular grid; edges: "
                f"{self.panel_edges!r}"
            )
        return self.theta < max_angle


def azimuthal_kernel(
    phase: PhaseFunction, mu: NDArray[np.float64], weights: NDArray[np.float64], modes: int, psi_points: int
) -> NDArray[np.float64]:
    """``2 pi w_j p_m(mu_i, mu_j)`` for m = 0..modes, shape (modes + 1, n, n), symmetrically normalised.

    ``mu`` and ``weights`` are all nodes (both hemispheres) with weights of ``f dmu`` on [-1, 1];
    ``psi_points`` trapezoid intervals on [0, pi]. Raises ValueError for bad sizes.
    """
    check_phase(phase)
    if not (isinstance(modes, int) and 0 <= modes <= 256):
        raise ValueError(f"modes = {modes!r} is not valid; valid range: integers 0 to 256")
    if not (isinstance(psi_points, int) and psi_points >= 8):
        raise ValueError(f"psi_points = {psi_points!r} is not valid; valid range: integers >= 8")
    psi = np.linspace(0.0, math.pi, psi_points + 1)
    trapezoid = np.full(psi.size, 1.0 / psi_points)
    trapezoid[[0, -1]] *= 0.5
    s = np.sqrt(np.clip(1.0 - mu**2, 0.0, None))
    kernel = np.empty((modes + 1, mu.size, mu.size))
    basis = np.cos(np.outer(psi, np.arange(modes + 1))) * trapezoid[:, None]  # (psi, m)
    for i in range(mu.size):
        cos_scatter = np.clip(mu[i] * mu[:, None] + s[i] * s[:, None] * np.cos(psi)[None, :], -1.0, 1.0)
        kernel[:, i, :] = (phase.pdf(cos_scatter) @ basis).T  # (m, j)
    scale = _symmetric_scaling(2.0 * math.pi * kernel[0], weights)
    return kernel * (2.0 * math.pi * np.outer(scale, scale) * weights[None, :])[None]


def _symmetric_scaling(s: NDArray[np.float64], weights: NDArray[np.float64]) -> NDArray[np.float64]:
    """``f > 0`` with ``f_i sum_j s_ij f_j w_j = 1`` for a symmetric positive ``s`` (Sinkhorn's iteration).

    Scaling ``s_ij -> f_i s_ij f_j`` keeps the matrix symmetric, so that every direction both receives
    an isotropic radiance unchanged (rows) and scatters out exactly its energy (columns).
    """
    f = np.ones(weights.size)
    for _ in range(1000):
        f_new = np.sqrt(f / (s @ (weights * f)))
        if np.max(np.abs(f_new / f - 1.0)) < 1e-15:
            return f_new
        f = f_new
    raise RuntimeError("the phase function's scaling on the angular grid did not converge")
