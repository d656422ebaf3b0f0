"""The radiative transfer equation for the tank's pencil beam, solved deterministically (numpy/scipy).

A beam of unit power enters a laterally infinite slab ``0 <= x <= length`` at the origin along +x
(absorption a, scattering b, phase function HG or isotropic; vacuum at both faces). The solver returns
what the Monte Carlo's radial tallies hold, on the same (annulus, x) bins and per launched photon:
the scattered fluence (1/mm^2) and the direction-filtered scattering-event density (1/mm^3: events at
rate b of photons arriving within ``max_angle`` of +x, the paper's estimator), with order 0 (the
uncollided beam, a line on the axis, and its first collisions) apart. See docs/transport.md.

Method. The once-scattered light is exact in real space (:mod:`mspsf.model.transport_single`). The
rest is solved in the lateral Fourier domain: with the lateral frequency k along y the radiance
``L(k, x, mu, phi)`` obeys

    mu dL/dx + (c + i k s cos phi) L = b int p L' dOmega' + b exp(-c x) p(mu),    s = sqrt(1 - mu^2),

a one-dimensional slab problem for every k. Directions are discrete ordinates in mu (panels in the polar
angle, the filter's cone a whole panel) and cosine modes in phi (:mod:`mspsf.model.transport_angles`);
``i cos phi`` couples mode m to m +- 1 and becomes real after the substitution ``L_m -> (-i)^m L_m``.
The resulting constant-coefficient linear system in x is solved exactly (no x grid) by its
eigenvectors, halved in size by the mu -> -mu symmetry as in DISORT (Stamnes et al. 1988), with
exponentials scaled from the face where they start. The discrete system's own once-scattered part is
subtracted in the same discretisation and the exact one added back, which removes the ray effects of
discrete ordinates from the singly scattered light. The annulus means follow from the encircled power
``P(R) = R int_0^inf F(k) J1(k R) dk`` of a cubic spline of F in ln k.
Lengths in mm, coefficients in 1/mm, angles in rad.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import interpolate, special

from mspsf.model._validation import check_medium
from mspsf.model.transport_angles import AngularGrid, azimuthal_kernel
from mspsf.model.transport_single import single_scattered_bins
from mspsf.scene import Medium, check_positive

__all__ = [
    "SOLVER_REVISION",
    "SlabBalance",
    "TransportDiscretisation",
    "TransportTallies",
    "forward_peak_nodes",
    "slab_balance",
    "transport_tallies",
    "transport_transform",
]

SOLVER_REVISION = 3
"""Bump when the solver's results change for the same discretisation, so stored solutions are redone."""
_K_NODES, _K_WEIGHTS = np.polynomial.legendre.leggauss(8)
"""Gauss-Legendre nodes per k panel of the Hankel sums (16 before: bins within 9e-6, 20 % slower)."""

CORE_FREQUENCY = 0.75
"""Lateral frequency (1/mm) up to which :meth:`TransportDiscretisation.for_medium` gives every frequency
the modes of :meth:`~TransportDiscretisation.modes_at`'s law: the transform of a 5 mm FWHM core (the
narrowest the validation resolves: the filtered events at b 0.05 /mm, g 0.9, 90 mm) falls to 1/e near
0.67 /mm. At b = 0.2 /mm the law gives 24 there, the default's modes."""
MAX_CHOSEN_MODES = 48
"""The most modes :meth:`TransportDiscretisation.for_medium` chooses (b < 0.017 /mm; 48 is the highest
count measured to converge: 36 -> 48 moved every width at b 0.05 /mm, g 0.9 by at most 0.013 %)."""


def _modes_law(k: NDArray[np.float64], extinction: float, scale: int = 1) -> NDArray[np.int64]:
    """``ceil(scale (4 + 8 log2(1 + k / c)))``: the azimuthal modes frequency ``k`` (1/mm) needs (see
    :meth:`TransportDiscretisation.modes_at`)."""
    return np.ceil(scale * (4.0 + 8.0 * np.log2(1.0 + k / extinction))).astype(np.int64)


def forward_peak_nodes(g: float) -> int:
    """Polar nodes per panel that resolve an HG forward peak of mean cosine ``g``: ``ceil(0.4 / (1 - |g|))``
    above |g| = 0.9 (8 at g = 0.95, where the peak, about (1 - g) rad wide, falls between 4 nodes per
    12.5-degree panel), else 0 (no need beyond the default's); ValueError unless -1 < g < 1."""
    if not -1.0 < g < 1.0:
        raise ValueError(f"g = {g!r} is not valid; expected -1 < g < 1")
    g = abs(g)
    return math.ceil(0.4 / (1.0 - g) - 1e-9) if g > 0.9 else 0


@dataclass(frozen=True)
class TransportDiscretisation:
    """Orders of the solver: polar nodes per panel, azimuthal modes, lateral frequencies.

    The defaults are the common media's (g <= 0.9, b >= 0.4 /mm); :meth:`for_medium` raises them
    where a medium needs it, and is what the solver uses when given no discretisation.

    Attributes
    ----------
    nodes : int
        Gauss-Legendre nodes per polar panel and hemisphere (default 4: widths within about 0.1 % of
        8 nodes up to g = 0.9 at b >= 0.2 /mm; the narrow cores at b <= 0.1 /mm moved by 0.13-1.5 %,
        and at g = 0.95 widths by up to 5.5 %: see :meth:`for_medium`, docs/transport.md).
    modes : int
        Highest azimuthal cosine mode (default 24: at b = 0.2 /mm, g = 0.9, x = 30 mm the scattered
        fluence of the first annulus is 22 % too high with 8 modes, 2 % with 16, 0.2 % with 24).
    k_per_decade : int
        Lateral frequencies per decade between ``k_min`` and ``k_split`` times the extinction c
        (default 8), plus k = 0.
    k_per_decade_high : int
        Frequencies per decade from ``k_split * c`` to ``k_max`` (default 4), where every mode is
        solved and F(k) is smooth in ln k (at b = 0.2 /mm, g = 0.9 the widths moved by at most 0.004 %
        against 8 per decade there, which cost 1.4x more).
    k_split : float
        Where the frequencies thin out, in units of the extinction (default 5) ...
    k_split_min : float
        ... but not below this frequency (1/mm; default 2): a once-scattered spike of the filtered
        events a few mm wide (b = 0.05 /mm, g = 0.5, x = 120 mm: core FWHM 9.6 mm) needs
        ``k_per_decade`` up to about 2 /mm (with the split at 5c = 0.25 /mm its FWHM moved by 0.69 %
        when the frequencies were doubled).
    x_nodes : int
        Gauss-Legendre nodes in each x bin for its mean (default 2).
    k_min, k_max : float
        Range of the lateral frequencies (1/mm; defaults 1e-4 and 20).
    psi_points : int
        Trapezoid intervals of the azimuthal kernel integral (default 720).
    adaptive_modes : bool
        Solve frequency k with only ``modes_at(k, c)`` modes (default True; see :meth:`modes_at`).
    axis_split : int
        The cone and the polar panel after it each cut into this many equal panels (default 1; see
        :func:`polar_panels` and :meth:`for_medium`).
    law_scale : int
        The modes of :meth:`modes_at`'s law multiplied by this (default 1; 2 doubles the modes at every
        frequency where ``modes`` does not cap them: the convergence study's doubling, with ``modes``).
    """

    nodes: int = 4
    modes: int = 24
    k_per_decade: int = 8
    k_per_decade_high: int = 4
    k_split: float = 5.0
    k_split_min: float = 2.0
    x_nodes: int = 2
    k_min: float = 1e-4
    k_max: float = 20.0
    psi_points: int = 720
    adaptive_modes: bool = True
    axis_split: int = 1
    law_scale: int = 1

    def __post_init__(self) -> None:
        for name, low, high in (
            ("nodes", 1, 64),
            ("modes", 0, 256),
            ("k_per_decade", 2, 200),
            ("k_per_decade_high", 1, 200),
            ("x_nodes", 1, 16),
            ("axis_split", 1, 16),
            ("law_scale", 1, 8),
        ):
            value = getattr(self, name)
            if not (isinstance(value, int) and low <= value <= high):
                raise ValueError(f"{name} = {value!r} is not valid; valid range: integers {low} to {high}")
        check_positive("k_min", self.k_min, "1/mm")
        check_positive("k_max", self.k_max, "1/mm")
        check_positive("k_split", self.k_split, "")
        check_positive("k_split_min", self.k_split_min, "1/mm")
        if not self.k_max > self.k_min:
            raise ValueError(f"k_max = {self.k_max!r} 1/mm is not above k_min = {self.k_min!r} 1/mm")

    @classmethod
    def for_medium(cls, medium: Medium) -> TransportDiscretisation:
        """The discretisation whose widths move by under 0.1 % when an order is doubled (issue 25;
        measured at ten media over b 0.01-1 /mm, g 0.5-0.95, with the exceptions in the docs).

        The default, raised where the medium needs it:

        * polar nodes: ``ceil(0.4 / (1 - |g|))`` per panel above |g| = 0.9 (8 at g = 0.95, where the
          phase function's peak, about (1 - g) rad wide, falls between the default's 4 nodes per
          12.5-degree panel);
        * frequencies: below b = 0.4 /mm, where the filtered events' r50 near the entry is 1-2 mm,
          8 per decade above the split (``k_per_decade_high``; at b = 0.2 /mm, g = 0.9 the events' r50
          at 30 mm moved by 0.133 % with 4 when they were doubled, 0.054 % with 8);
        * azimuthal modes: every frequency up to :data:`CORE_FREQUENCY` (the narrowest cores', 5-10 mm
          FWHM) gets the modes of :meth:`modes_at`'s law, at most :data:`MAX_CHOSEN_MODES`: 24 from
          b = 0.17 /mm up, 29 at b = 0.1, 36 at b = 0.05, 48 below b = 0.017 (with 24, doubling them
          moved a core FWHM by 0.20 % at b 0.1 and 0.05, g 0.9, 1.17 % at b 0.05, g 0.5 and 0.66 % at
          b 0.01, g 0.5; with the rule's modes doubled 0.034 % at b 0.05, g 0.9, 0.090 % at b 0.1,
          g 0.8, but still 0.22 % at b 0.1, g 0.9 and b 0.05, g 0.5 and 0.34 % at b 0.01, g 0.5);
        * the panels next to the axis: below b = 0.2 /mm, where the cores are a few mm wide, at least
          8 nodes on the cone and on the panel after it (``axis_split``), 12 below b = 0.1 /mm at
          |g| >= 0.9 (at b = 0.05 /mm, g = 0.9 the events' 5 mm core at 90 mm moved by 0.197 % from
          8 to 12), unless the panels carry 8 nodes already (g >= 0.95).

        Measured: docs/transport.md "Convergence", fifth and seventh passes.
        """
        g = abs(check_medium(medium).phase.mean_cosine)
        nodes = max(cls.nodes, forward_peak_nodes(g))
        b, c = medium.scattering, medium.extinction
        core_modes = int(_modes_law(np.array([CORE_FREQUENCY]), c)[0])
        modes = min(MAX_CHOSEN_MODES, max(cls.modes, core_modes))
        axis_nodes = 12 if b < 0.1 and g >= 0.9 else 8 if b < 0.2 else 1
        axis_split = 1 if nodes >= 8 else math.ceil(axis_nodes / nodes)
        return cls(nodes=nodes, modes=modes, axis_split=axis_split, k_per_decade_high=8 if b < 0.4 else 4)

    def refined(self, factor: int = 2) -> TransportDiscretisation:
        """Every order multiplied by ``factor`` (the convergence study's doubling), k_max included."""
        return replace(
            self,
            nodes=self.nodes * factor,
            modes=self.modes * factor,
            law_scale=self.law_scale * factor,
            k_per_decade=self.k_per_decade * factor,
            k_per_decade_high=self.k_per_decade_high * factor,
            x_nodes=self.x_nodes * factor,
            psi_points=self.psi_points * factor,
            k_max=self.k_max * factor,
        )

    def modes_at(self, k: NDArray[np.float64], extinction: float) -> NDArray[np.int64]:
        """Highest azimuthal mode solved at each frequency ``k`` (1/mm) in a medium of extinction c.

        ``min(modes, ceil(law_scale (4 + 8 log2(1 + k / c))))``: at ``law_scale`` 1, 4 modes at low k, 9
        at ``k / c = 0.5``, 15 at 1.5, 24 from 4.7 on (all at every k when ``adaptive_modes`` is False).
        Measured at b = 0.2 /mm, g = 0.9 against 24 modes: 4 modes leave the transform within 3e-6 of its
        k = 0 value up to k / c = 0.15, 8 within 4e-7 at 0.5, 16 within 6e-8 at 1.5; beyond, all 24 are
        needed (16 modes: 8e-4 at k / c = 50). The default solve is 2.4-2.7x faster, its bins within 7e-5
        of all modes. Above k of about 2 /mm the law does not converge: docs/transport.md, ninth pass.
        """
        if not self.adaptive_modes:
            return np.full(k.shape, self.modes)
        return np.minimum(self.modes, _modes_law(k, extinction, self.law_scale))

    def frequencies(self, extinction: float) -> NDArray[np.float64]:
        """The lateral frequencies solved (1/mm) in a medium of extinction c (1/mm): 0, then log-spaced
        from k_min, ``k_per_decade`` up to ``max(k_split * c, k_split_min)`` and ``k_per_decade_high``
        beyond."""
        split = min(max(self.k_split * extinction, self.k_split_min, self.k_min), self.k_max)
        low = np.geomspace(
            self.k_min, split, max(2, math.ceil(math.log10(split / self.k_min) * self.k_per_decade) + 1)
        )
        high = np.geomspace(
            split, self.k_max, max(2, math.ceil(math.log10(self.k_max / split) * self.k_per_decade_high) + 1)
        )
        return np.unique(np.concatenate([[0.0], low, high]))


_WIDEST_PANEL = math.radians(12.5)
"""Widest polar panel beyond the first two (rad). History (b = 0.2 /mm, g = 0.9): panels growing by 1.5
up to pi/2 (16.9 and 25.3 degrees wide) moved the widths by up to 0.53 % when the 4 nodes per panel
were doubled, all of it from those two; capped at 15 degrees (9 panels, 36 nodes) 0.06 %. Now the
cone's two 5-degree neighbours are one panel (5-15 degrees) and the rest six of 12.5 degrees (8 panels,
32 nodes, (32/36)^3 = 0.70 of the eigenproblems' cost). Against the 15-degree panels with 8 nodes
(studies/transport_panels.py, widths at 30-180 mm) every width moves by at most 0.037 % at b = 0.2
and 0.4611 /mm, g = 0.9 and b = 0.05 /mm, g = 0.5 (the 15-degree panels with 4 nodes: 0.060 %), but
the filtered events' core FWHM at b = 0.05, g = 0.5 (0.325 %, 0.300 % before: docs/transport.md)."""


def polar_panels(max_angle: float | None, axis_split: int = 1) -> tuple[float, ...]:
    """Polar panel edges (rad) of the forward hemisphere: 0, the cone (default 5 degrees), one panel of
    twice its width (at most 12.5 degrees or the cone's), then equal panels of at most 12.5 degrees (but
    not narrower than the cone) up to pi/2 (0, 5, 15, 27.5, 40, 52.5, 65, 77.5, 90 deg). With
    ``axis_split`` > 1 the cone and the panel after it are each cut into that many equal panels
    (2: 0, 2.5, 5, 10, 15, 27.5, ... deg)."""
    first = math.radians(5.0) if max_angle is None else max_angle
    if not 0.0 < first <= math.pi / 2:
        raise ValueError(f"max_angle = {max_angle!r} rad is not valid; valid range: 0 < max_angle <= pi/2")
    edges = [0.0, first, first + min(2.0 * first, max(_WIDEST_PANEL, first))]
    rest = math.pi / 2 - edges[-1]
    if rest > 0:
        count = math.ceil(rest / max(_WIDEST_PANEL, first) - 1e-9)
        edges += [edges[-1] + rest * (i + 1) / count for i in range(count)]
    edges = [e for e in edges if e < math.pi / 2 - 0.5 * first] + [math.pi / 2]
    pairs = itertools.pairwise(edges[:3])
    near = [lo + (hi - lo) * i / axis_split for lo, hi in pairs for i in range(1, axis_split)]
    return tuple(sorted(edges + near))


def _azimuthal_coupling(modes: int) -> NDArray[np.float64]:
    """The real matrix of ``i cos(phi)`` on the modes ``(-i)^m L_m`` of ``L = sum_m L_m cos(m phi)``.

    ``cos(phi) L`` has the modes ``L_1 / 2`` (m = 0), ``L_0 + L_2 / 2`` (m = 1) and
    ``(L_{m-1} + L_{m+1}) / 2``; the substitution turns ``i`` times that into ``+T[m, m+1]`` above and
    ``-T[m, m-1]`` below the diagonal. Modes above ``modes`` are dropped.
    """
    k = np.zeros((modes + 1, modes + 1))
    for m in range(modes):
        k[m, m + 1] = 0.5
        k[m + 1, m] = -(1.0 if m == 0 else 0.5)
    return k


def _bin_nodes(x_edges: NDArray[np.float64], nodes: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Gauss nodes in every x bin and the weights of the bin mean, shapes (nx, nodes)."""
    t, w = np.polynomial.legendre.leggauss(nodes)
    lo, hi = x_edges[:-1, None], x_edges[1:, None]
    return lo + (t + 1.0) * (hi - lo) / 2.0, np.broadcast_to(w / 2.0, (lo.size, nodes))


@dataclass(frozen=True)
class _Slab:
    """Everything that does not depend on k: medium, geometry, directions, kernel."""

    medium: Medium
    length: float
    max_angle: float | None
    disc: TransportDiscretisation

    @cached_property
    def grid(self) -> AngularGrid:
        return AngularGrid(polar_panels(self.max_angle, self.disc.axis_split), self.disc.nodes)

    @cached_property
    def kernel(self) -> NDArray[np.float64]:
        g = self.grid
        mu = np.concatenate([g.mu, -g.mu])
        w = np.concatenate([g.weights, g.weights])
        return azimuthal_kernel(self.medium.phase, mu, w, self.disc.modes, self.disc.psi_points)

    def readouts(self, modes: int) -> dict[str, NDArray[np.float64]]:
        """Weights over (hemisphere, node, mode 0..modes), flattened to (2, N), of the fluence (``2 pi w``
        on mode 0), of the radiance within the cone and of the net flux along +x (``+-2 pi w mu``)."""
        g, m1 = self.grid, modes + 1
        flu = np.zeros((2, g.mu.size, m1))
        flu[:, :, 0] = 2.0 * math.pi * g.weights
        cone = np.zeros_like(flu)
        if self.max_angle is None:
            cone[:] = flu
        else:
            inside = g.cone(self.max_angle)
            cone[0, inside, 0] = 2.0 * math.pi * g.weights[inside]
        flux = np.zeros_like(flu)
        flux[0, :, 0] = 2.0 * math.pi * g.weights * g.mu
        flux[1, :, 0] = -flux[0, :, 0]
        return {name: w.reshape(2, -1) for name, w in (("fluence", flu), ("cone", cone), ("flux", flux))}

    def operators(self, modes: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``alpha`` at k = 0, the k-coefficient ``diag(s) (x) K`` and ``beta`` on modes 0..modes
        (N x N, N = n (modes + 1))."""
        g, m1 = self.grid, modes + 1
        n = g.mu.size
        b, c = self.medium.scattering, self.medium.extinction
        kern = self.kernel  # (m, 2n, 2n)
        alpha = np.zeros((n, m1, n, m1))
        beta = np.zeros((n, m1, n, m1))
        for m in range(m1):
            alpha[:, m, :, m] = -b * kern[m, :n, :n]
            beta[:, m, :, m] = -b * kern[m, :n, n:]
        alpha = alpha.reshape(n * m1, n * m1) + c * np.eye(n * m1)
        s = np.sqrt(1.0 - g.mu**2)
        coupling = np.kron(np.diag(s), _azimuthal_coupling(modes))
        return alpha, coupling, beta.reshape(n * m1, n * m1)

    def sources(self, modes: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """First-collision source ``b p(+-mu_i)`` on mode 0 of 0..modes, per hemisphere, flattened (N,),
        scaled to integrate to b on the grid (the discrete system conserves the first collisions'
        energy)."""
        g, m1 = self.grid, modes + 1
        b = self.medium.scattering
        q = np.zeros((2, g.mu.size, m1))
        forward, backward = self.medium.phase.pdf(g.mu), self.medium.phase.pdf(-g.mu)
        total = 2.0 * math.pi * float(g.weights @ (forward + backward))  # 1 but for the rule's error
        q[0, :, 0] = b * forward / total
        q[1, :, 0] = b * backward / total
        return q[0].ravel(), q[1].ravel()


def _by_modes(slab: _Slab, k: NDArray[np.float64]) -> list[tuple[int, NDArray[np.int64]]]:
    """The frequencies grouped by the number of modes they are solved with: (modes, indices into k)."""
    modes = slab.disc.modes_at(k, slab.medium.extinction)
    return [(int(m), np.flatnonzero(modes == m)) for m in np.unique(modes)]


def _solve_all_orders(
    slab: _Slab, k: NDArray[np.float64], x: NDArray[np.float64], names: tuple[str, ...] = ("fluence", "cone")
) -> list[NDArray[np.float64]]:
    """The readouts ``names`` of the discrete system's scattered radiance at (k, x): (nk, nx) each."""
    outs = [np.empty((k.size, x.size)) for _ in names]
    for modes, indices in _by_modes(slab, k):
        _solve_modes(slab, modes, k, indices, x, names, outs)
    return outs


def _solve_modes(
    slab: _Slab,
    modes: int,
    k: NDArray[np.float64],
    indices: NDArray[np.int64],
    x: NDArray[np.float64],
    names: tuple[str, ...],
    outs: list[NDArray[np.float64]],
) -> None:
    """:func:`_solve_all_orders` for the frequencies ``k[indices]`` on modes 0..modes, into ``outs``.

    One frequency at a time: stacked, the (frequencies, N, N) complex arrays of the eigenvectors left
    the cache on every elementwise step (1.35x the time at b = 0.2 /mm, g = 0.9).
    """
    alpha0, coupling, beta = slab.operators(modes)
    q_plus, q_minus = slab.sources(modes)
    inv_mu = np.repeat(1.0 / slab.grid.mu, modes + 1)[:, None]
    c, length = slab.medium.extinction, slab.length
    nn = inv_mu.size
    readout = np.stack([slab.readouts(modes)[name] for name in names], axis=1)  # (2, names, N)
    minus0, plus0, scaled = inv_mu * (alpha0 - beta), inv_mu * (alpha0 + beta), inv_mu * coupling
    q_sum, q_diff = inv_mu[:, 0] * (q_plus + q_minus), inv_mu[:, 0] * (q_plus - q_minus)
    shift = c**2 * np.eye(nn)
    beam = np.exp(-c * x)
    for i in indices:
        minus, plus = minus0 + k[i] * scaled, plus0 + k[i] * scaled  # X - Y, X + Y
        product = minus @ plus
        lam2, v = np.linalg.eig(product)
        lam, basis = _conjugate_pairs(lam2)
        # (X + Y) v / lam from one real product: v's columns are real or conjugate pairs
        u = _from_real_basis(plus @ _real_basis(v, basis), basis) / lam
        gp_plus, gp_minus = (v + u) / 2.0, (v - u) / 2.0  # modes exp(-lam x)
        # Particular solution Z exp(-c x) of [[X - c, Y], [Y, X + c]] Z = [q+/mu, q-/mu] in the sum S and
        # difference D of its halves: ((X - Y)(X + Y) - c^2) S = (X - Y)(q+ + q-)/mu + c (q+ - q-)/mu,
        # (X - Y) D = (q+ - q-)/mu + c S.
        z_sum = np.linalg.solve(product - shift, minus @ q_sum + c * q_diff)
        z_diff = np.linalg.solve(minus, q_diff + c * z_sum)
        z_plus, z_minus = (z_sum + z_diff) / 2.0, (z_sum - z_diff) / 2.0
        # Boundary conditions L+(0) = 0, L-(length) = 0 on the modes exp(-lam x) (A) and exp(-lam (L - x))
        # (B): [[G+, G- E], [G- E, G+]] [A, B] = [r+, r-], solved for A + B and A - B; A and B are real
        # or conjugate pairs like the columns, so each system is solved as a real one.
        r_plus, r_minus = -z_plus, -z_minus * math.exp(-c * length)
        shifted = gp_minus * np.exp(-lam * length)
        a_plus_b = _solve_paired(gp_plus + shifted, r_plus + r_minus, basis)
        a_minus_b = _solve_paired(gp_plus - shifted, r_plus - r_minus, basis)
        a_coef, b_coef = (a_plus_b + a_minus_b) / 2.0, (a_plus_b - a_minus_b) / 2.0
        ra = readout[0] @ gp_plus + readout[1] @ gp_minus  # (names, modes): modes exp(-lam x)
        rb = readout[0] @ gp_minus + readout[1] @ gp_plus  # modes exp(-lam (L - x))
        value = (
            (a_coef * ra) @ np.exp(-lam[:, None] * x) + (b_coef * rb) @ np.exp(-lam[:, None] * (length - x))
        ).real
        value += np.outer(readout[0] @ z_plus + readout[1] @ z_minus, beam)
        for n, out in enumerate(outs):
            out[i] = value[n]


def _conjugate_pairs(lam2: NDArray[np.complex128]) -> tuple[NDArray[np.complex128], NDArray[np.int64]]:
    """The decay rates ``sqrt(lam2)`` (Re > 0) of a real matrix's eigenvalues, and the first column of
    each conjugate pair (LAPACK returns a pair as adjacent columns, positive imaginary part first).

    Raises RuntimeError where an eigenvalue is real and not positive (a mode that does not decay):
    the real forms below would not hold.
    """
    first = np.flatnonzero(lam2.imag > 0)
    lone = lam2.imag == 0
    if np.any(lam2.real[lone] <= 0) or np.any(lam2[first + 1] != np.conj(lam2[first])):
        raise RuntimeError(
            "the slab's eigenvalues are not positive or conjugate pairs: a mode does not decay"
        )
    return np.sqrt(lam2.astype(complex)), first


def _real_basis(v: NDArray[np.complex128], first: NDArray[np.int64]) -> NDArray[np.float64]:
    """Real columns spanning ``v``: a real column as it is, a pair (j, j + 1) as Re v_j, Im v_j."""
    real = np.ascontiguousarray(v.real)
    real[:, first + 1] = v.imag[:, first]
    return real


def _from_real_basis(w: NDArray[np.float64], first: NDArray[np.int64]) -> NDArray[np.complex128]:
    """The complex columns back from :func:`_real_basis`'s (after a real linear map)."""
    out = w.astype(complex)
    out[:, first] += 1j * w[:, first + 1]
    out[:, first + 1] = np.conj(out[:, first])
    return out


def _solve_paired(
    matrix: NDArray[np.complex128], rhs: NDArray[np.float64], first: NDArray[np.int64]
) -> NDArray[np.complex128]:
    """``matrix^-1 rhs`` for a real ``rhs`` and a complex ``matrix`` whose columns are real or conjugate
    pairs (j, j + 1), so the solution is real or conjugate on the same pairs: the real system in
    ``Re a_j, Im a_j`` (``M_j a_j + conj(M_j) conj(a_j) = 2 Re M_j Re a_j - 2 Im M_j Im a_j``), one real
    factorisation instead of a complex one (4x the work)."""
    real = matrix.real.copy()
    real[:, first] *= 2.0
    real[:, first + 1] = -2.0 * matrix.imag[:, first]
    y = np.linalg.solve(real, rhs)
    return _from_real_basis(y[None, :], first)[0]


def _solve_first_order(slab: _Slab, k: NDArray[np.float64], x: NDArray[np.float64]):
    """The discrete system's once-scattered part (no scattering operator), same readouts, (nk, nx)."""
    out_f = np.zeros((k.size, x.size))
    out_c = np.zeros((k.size, x.size))
    for modes, indices in _by_modes(slab, k):
        out_f[indices], out_c[indices] = _first_order_modes(slab, modes, k[indices], x)
    return out_f, out_c


def _first_order_modes(slab: _Slab, modes: int, k: NDArray[np.float64], x: NDArray[np.float64]):
    """:func:`_solve_first_order` for the frequencies ``k`` on modes 0..modes."""
    g = slab.grid
    kappa, w = np.linalg.eig(_azimuthal_coupling(modes))
    weight0 = w[0, :] * np.linalg.inv(w)[:, 0]  # mode-0 response to a mode-0 source, per eigenvalue
    c, length = slab.medium.extinction, slab.length
    q_plus, q_minus = (q.reshape(g.mu.size, -1)[:, 0] for q in slab.sources(modes))
    s = np.sqrt(1.0 - g.mu**2)
    out_f = np.zeros((k.size, x.size))
    out_c = np.zeros((k.size, x.size))
    inside = np.ones(g.mu.size, bool) if slab.max_angle is None else g.cone(slab.max_angle)
    xx = x[None, None, :]
    for i in range(g.mu.size):
        sigma = (c + k[:, None, None] * s[i] * kappa[None, :, None]) / g.mu[i]  # (nk, modes, 1)
        for sign, source in ((1.0, q_plus[i]), (-1.0, q_minus[i])):
            if sign > 0:
                rate, span = sigma - c, xx
            else:
                rate, span = sigma + c, length - xx
            small = np.abs(rate * span) < 1e-8
            safe = np.where(small, 1.0, rate)
            factor = np.where(small, span, -np.expm1(-rate * span) / safe)
            value = (source / g.mu[i]) * np.exp(-c * xx) * factor
            total = np.einsum("j,kjx->kx", weight0, value).real * 2.0 * math.pi * g.weights[i]
            out_f += total
            if sign > 0 and inside[i]:
                out_c += total
    return out_f, out_c


def transport_transform(
    medium: Medium,
    length: float,
    x: ArrayLike,
    max_angle: float | None = math.radians(5.0),
    discretisation: TransportDiscretisation | None = None,
    *,
    orders: str = "multiple",
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Lateral Fourier transforms at ``x`` (mm) of the discrete system's scattered light.

    Returns ``(k, fluence, cone)``: the frequencies (1/mm), the transformed fluence (per unit power,
    dimensionless: its value at k = 0 is the fluence integrated over the plane, 1/mm^2 * mm^2) and the
    transformed radiance integrated over the cone, shapes (nk, nx). ``orders``: ``"all"`` (every
    scattered order of the discrete system), ``"first"`` (its once-scattered part) or ``"multiple"``
    (the difference: twice and more). ``discretisation`` None: :meth:`TransportDiscretisation.for_medium`.
    """
    slab = _slab(medium, length, max_angle, discretisation)
    xx = np.asarray(x, dtype=np.float64)
    if xx.ndim != 1 or np.any(xx < 0) or np.any(xx > slab.length):
        raise ValueError(f"x = {x!r} is not valid; expected a 1-D array of depths in [0, {slab.length}] mm")
    if orders not in ("all", "first", "multiple"):
        raise ValueError(f"orders = {orders!r} is not valid; valid: 'all', 'first', 'multiple'")
    k = slab.disc.frequencies(slab.medium.extinction)
    if orders == "first":
        return (k, *_solve_first_order(slab, k, xx))
    f_all, c_all = _solve_all_orders(slab, k, xx)
    if orders == "all":
        return k, f_all, c_all
    f_one, c_one = _solve_first_order(slab, k, xx)
    return k, f_all - f_one, c_all - c_one


@dataclass(frozen=True)
class SlabBalance:
    """Where the beam's power goes in the discrete system (fractions of the launched power, k = 0).

    ``reflected`` leaves through x = 0, ``transmitted`` through x = length (uncollided included),
    ``absorbed`` is ``a`` times the plane-integrated fluence integrated over the slab.
    """

    reflected: float
    transmitted: float
    absorbed: float


def slab_balance(
    medium: Medium,
    length: float,
    max_angle: float | None = math.radians(5.0),
    discretisation: TransportDiscretisation | None = None,
    *,
    panels: int = 40,
) -> SlabBalance:
    """Reflected, transmitted and absorbed fractions of a unit beam from the solver's net flux and fluence.

    The fluence is integrated over x by Gauss-Legendre panels (8 nodes) graded geometrically towards
    both faces, where the exponentials of the grazing directions live (``panels`` per half).
    """
    slab = _slab(medium, length, max_angle, discretisation)
    half = 0.5 * slab.length
    inner = half * np.geomspace(1e-7, 1.0, panels + 1)
    edges = np.concatenate([[0.0], inner, slab.length - inner[-2::-1], [slab.length]])
    t, w = np.polynomial.legendre.leggauss(8)
    lo, hi = edges[:-1, None], edges[1:, None]
    xq = (lo + (t + 1.0) * (hi - lo) / 2.0).ravel()
    wq = (w * (hi - lo) / 2.0).ravel()
    x = np.concatenate([[0.0, slab.length], xq])
    fluence, flux = _solve_all_orders(slab, np.zeros(1), x, ("fluence", "flux"))
    c, a = slab.medium.extinction, slab.medium.absorption
    uncollided_absorbed = a * (-math.expm1(-c * slab.length) / c if c > 0 else slab.length)
    return SlabBalance(
        reflected=float(-flux[0, 0]),
        transmitted=float(flux[0, 1] + math.exp(-c * slab.length)),
        absorbed=float(a * fluence[0, 2:] @ wq + uncollided_absorbed),
    )


def _slab(
    medium: Medium, length: float, max_angle: float | None, disc: TransportDiscretisation | None
) -> _Slab:
    """The checked problem; ``disc`` None: :meth:`TransportDiscretisation.for_medium`."""
    medium = check_medium(medium)
    if disc is None:
        disc = TransportDiscretisation.for_medium(medium)
    length = check_positive("length", length, "mm")
    if max_angle is not None:
        max_angle = check_positive("max_angle", max_angle, "rad")
        if max_angle > math.pi / 2:
            raise ValueError(
                f"max_angle = {max_angle!r} rad is not valid; valid range: 0 < max_angle <= pi/2"
            )
    if not isinstance(disc, TransportDiscretisation):
        raise ValueError(f"discretisation = {disc!r} is not a TransportDiscretisation")
    return _Slab(medium, length, max_angle, disc)


def annulus_means(k: NDArray[np.float64], transform: NDArray[np.float64], r_edges: NDArray[np.float64]):
    """Mean over each annulus of the inverse Hankel transform of ``transform`` (nk, ...) on ``k`` (1/mm).

    ``P(R) = R int F(k) J1(k R) dk`` (the power within R) from a cubic spline of F in ln k (F constant
    below the first nonzero k), by 8-point Gauss-Legendre panels of at most a quarter period of J1 at
    the largest radius; the annulus mean is ``dP / (pi d(R^2))``. Above the last k, F is held at its
    last value ``F_K``, whose part ``R int_K^inf F_K J1(k R) dk = F_K J0(K R)`` is added exactly: a
    point of power F_K on the axis, in the first annulus. (Cut to zero there instead, the transform's
    edge rang out to every radius as ``F_K J0(K R)``: at b = 0.01 /mm, g = 0.95 the filtered events'
    rms radius at 30 mm moved by 25 % when K went from 20 to 40 /mm; with the point 0.001 % at
    b = 0.05 /mm, g = 0.9, against 2.2 % before: docs/transport.md.)
    """
    positive = k > 0
    lk = np.log(k[positive])
    spline = interpolate.CubicSpline(lk, transform[positive], axis=0)
    r_max = float(r_edges[-1])
    step = min(0.5 * math.pi / r_max, 0.05)
    panels = np.arange(0.0, k[-1] + step, step)
    panels[-1] = k[-1]
    lo, hi = panels[:-1, None], panels[1:, None]
    nodes = (lo + (_K_NODES + 1.0) * (hi - lo) / 2.0).ravel()
    weights = (_K_WEIGHTS * (hi - lo) / 2.0).ravel()
    first = k[positive][0]
    power = np.zeros((r_edges.size, *transform.shape[1:]))
    trailing = (1,) * (transform.ndim - 1)
    for part in np.array_split(np.arange(nodes.size), max(1, nodes.size * r_edges.size // 2_000_000)):
        values = spline(np.log(np.maximum(nodes[part], first)))
        values *= weights[part].reshape(-1, *trailing)
        power += np.tensordot(special.j1(np.outer(nodes[part], r_edges)), values, axes=(0, 0))  # (edges, ...)
    power *= r_edges.reshape(-1, *trailing)
    power += np.multiply.outer(np.where(r_edges > 0, special.j0(k[-1] * r_edges), 0.0), transform[-1])
    return np.diff(power, axis=0) / (math.pi * np.diff(r_edges**2))[:, None]


@dataclass(frozen=True)
class TransportTallies:
    """The solver's answer on the Monte Carlo's bins, per launched photon (see :func:`transport_tallies`).

    ``radial_fluence`` (1/mm^2) and ``radial_slice`` (1/mm^3) have shape (2, nr, nx) like the Monte
    Carlo's radial tallies: order 0 the uncollided beam (fluence) or its first collisions (events), all
    in the first annulus; order 1 everything scattered. ``single_*`` are the exact once-scattered
    parts (nr, nx), included in order 1.
    """

    r_edges: NDArray[np.float64]
    x_edges: NDArray[np.float64]
    radial_fluence: NDArray[np.float64]
    radial_slice: NDArray[np.float64]
    single_fluence: NDArray[np.float64]
    single_slice: NDArray[np.float64]


def _check_edges(name: str, edges: ArrayLike, low: float, high: float) -> NDArray[np.float64]:
    e = np.asarray(edges, dtype=np.float64)
    if e.ndim != 1 or e.size < 2 or not np.all(np.isfinite(e)) or np.any(np.diff(e) <= 0):
        raise ValueError(f"{name} = {edges!r} is not valid; expected >= 2 increasing finite edges in mm")
    if e[0] < low or e[-1] > high:
        raise ValueError(f"{name} spans [{e[0]}, {e[-1]}] mm; valid range: [{low}, {high}] mm")
    return e


def transport_tallies(
    medium: Medium,
    length: float,
    r_edges: ArrayLike,
    x_edges: ArrayLike,
    max_angle: float | None = math.radians(5.0),
    discretisation: TransportDiscretisation | None = None,
) -> TransportTallies:
    """Scattered fluence and filtered event density of the tank's beam on (annulus, x) bins.

    ``medium`` (1/mm), slab ``length`` (mm), ``r_edges`` (mm, from 0), ``x_edges`` (mm, within the slab),
    ``max_angle`` (rad, the filter's cone half-angle, at most pi/2; None: no filter), ``discretisation``
    (None: :meth:`TransportDiscretisation.for_medium`). Bin means per launched photon: see
    :class:`TransportTallies`.
    """
    slab = _slab(medium, length, max_angle, discretisation)
    r_e = _check_edges("r_edges", r_edges, 0.0, math.inf)
    if r_e[0] != 0.0:
        raise ValueError(f"r_edges[0] = {r_e[0]!r}; the annuli must start on the axis (r_edges[0] = 0)")
    x_e = _check_edges("x_edges", x_edges, 0.0, slab.length)
    xg, wg = _bin_nodes(x_e, slab.disc.x_nodes)
    k, fluence_k, cone_k = transport_transform(
        slab.medium, slab.length, xg.ravel(), max_angle, slab.disc, orders="multiple"
    )
    b, c = slab.medium.scattering, slab.medium.extinction
    multiple = annulus_means(k, np.concatenate([fluence_k, b * cone_k], axis=1), r_e)
    nx = x_e.size - 1
    mean = (multiple.reshape(r_e.size - 1, 2, nx, slab.disc.x_nodes) * wg[None, None]).sum(axis=-1)
    single_f, single_s = single_scattered_bins(slab.medium, slab.length, r_e, x_e, max_angle)
    lo, hi = x_e[:-1], x_e[1:]
    mean_beam = np.exp(-c * lo) * -np.expm1(-c * (hi - lo)) / (c * (hi - lo)) if c > 0 else np.ones(nx)
    uncollided = mean_beam / (math.pi * r_e[1] ** 2)
    fluence = np.zeros((2, r_e.size - 1, nx))
    events = np.zeros_like(fluence)
    fluence[0, 0] = uncollided
    events[0, 0] = b * uncollided
    fluence[1] = mean[:, 0] + single_f
    events[1] = mean[:, 1] + single_s
    return TransportTallies(r_e, x_e, fluence, events, single_f, single_s)
