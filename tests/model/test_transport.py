"""The slab transport solver (mspsf.model.transport) against closed forms and independent solutions.

References, none computed by mspsf.model.transport: the uncollided beam ``exp(-c x)``; the
once-scattered light by scipy's adaptive double quadrature of its definition in real space (a line
source ``b exp(-c x')`` seen at distance d under the angle Theta); the reflectance of a thick
isotropically scattering slab, ``1 - H(1) sqrt(1 - omega)`` with Chandrasekhar's H function solved
here from its integral equation (and checked on his moment identity); energy conservation; the Hankel
pair (annulus means integrated over the plane against the transform at k = 0). Each check is also run
on a deliberately wrong input (b or omega changed by 1 %, the phase kernel left unscaled) to show
that it fails.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import integrate

from mspsf.model import transport, transport_angles
from mspsf.model.transport import (
    TransportDiscretisation,
    slab_balance,
    transport_tallies,
    transport_transform,
)
from mspsf.model.transport_single import single_scattered_bins
from mspsf.scene import HenyeyGreenstein, Isotropic, Medium
from mspsf.validate.radial import RADIAL_STATISTICS

CONE = math.radians(5.0)
COARSE = TransportDiscretisation(nodes=3, modes=4, k_per_decade=6)


def _hg(cos_theta: float, g: float) -> float:
    """Henyey-Greenstein pdf per steradian, written out here."""
    d = 1.0 + g * g - 2.0 * g * cos_theta
    return (1.0 - g * g) / (4.0 * math.pi * d * math.sqrt(d))


def _single_point(b: float, c: float, g: float, length: float, x: float, r: float, cone: bool) -> float:
    """Once-scattered fluence (1/mm^2) at (x, r) from its definition: a line source on the axis."""

    def integrand(xs: float) -> float:
        d = math.hypot(x - xs, r)
        cos_theta = (x - xs) / d
        if cone and cos_theta < math.cos(CONE):
            return 0.0
        return b * math.exp(-c * xs) * _hg(cos_theta, g) * math.exp(-c * d) / d**2

    cut = x - r / math.tan(CONE)
    points = [p for p in (x, cut) if 0.0 < p < length] if cone else [x]
    return integrate.quad(integrand, 0.0, length, points=points, limit=400, epsabs=0.0, epsrel=1e-9)[0]


def _single_annulus(b, c, g, length, x, r_lo, r_hi, cone=False):
    """Annulus mean of :func:`_single_point` by adaptive quadrature in r (1/mm^2)."""
    area = math.pi * (r_hi**2 - r_lo**2)
    value = integrate.quad(
        lambda r: 2.0 * math.pi * r * _single_point(b, c, g, length, x, r, cone),
        r_lo,
        r_hi,
        epsabs=0.0,
        epsrel=1e-8,
        limit=200,
    )[0]
    return value / area


def _chandrasekhar_h(omega: float, mu: float, nodes: int = 400) -> tuple[float, float]:
    """H(mu) of isotropic scattering with albedo ``omega`` < 1 and its zeroth moment ``int_0^1 H dmu``.

    Iterates ``H(mu) = 1 + (omega / 2) mu H(mu) int_0^1 H(mu') / (mu + mu') dmu'`` (Chandrasekhar,
    Radiative Transfer, 1960, ch. V) on Gauss-Legendre nodes, then evaluates the equation at ``mu``.
    """
    t, w = np.polynomial.legendre.leggauss(nodes)
    m, w = (t + 1.0) / 2.0, w / 2.0
    h = np.ones(nodes)
    for _ in range(5000):
        h_new = 1.0 + 0.5 * omega * m * h * ((h * w)[None, :] / (m[:, None] + m)).sum(axis=1)
        if np.max(np.abs(h_new - h)) < 1e-14:
            break
        h = h_new
    return 1.0 / (1.0 - 0.5 * omega * mu * float(((h * w) / (mu + m)).sum())), float(h @ w)


# --- closed forms -------------------------------------------------------------------------------


def test_no_scattering_leaves_the_uncollided_beam_only() -> None:
    medium = Medium(0.01, 0.0, HenyeyGreenstein(0.9))
    r_edges, x_edges = np.arange(0.0, 6.0), np.array([0.0, 20.0, 60.0, 100.0])
    t = transport_tallies(medium, 100.0, r_edges, x_edges, CONE, COARSE)
    assert np.all(t.radial_fluence[1] == 0.0) and np.all(t.radial_slice == 0.0)
    expected = (
        (np.exp(-0.01 * x_edges[:-1]) - np.exp(-0.01 * x_edges[1:])) / (0.01 * np.diff(x_edges)) / math.pi
    )
    np.testing.assert_allclose(t.radial_fluence[0, 0], expected, rtol=1e-6)
    assert np.all(t.radial_fluence[0, 1:] == 0.0)


@pytest.mark.parametrize(("x", "r_lo", "r_hi"), [(30.0, 0.0, 1.0), (90.0, 4.0, 5.0), (150.0, 10.0, 11.0)])
def test_once_scattered_matches_adaptive_quadrature(x: float, r_lo: float, r_hi: float) -> None:
    """The t-substitution quadrature against scipy's adaptive quadrature in (r, x'), at one x.

    At r = 4-5 mm (x = 90) and 10-11 mm (x = 150) the cone's edge cuts the source line inside the slab.
    Measured: agreement to 1e-10 (fluence and cone); a scattering coefficient 1 % off is 1 % off.
    """
    b, a, g, length = 0.1, 0.0003, 0.9, 184.0
    medium = Medium(a, b, HenyeyGreenstein(g))
    x_edges = np.array([x - 1e-4, x + 1e-4])  # a thin bin: its mean is the value at x to 1e-9
    r_edges = np.array([0.0, r_lo, r_hi]) if r_lo > 0 else np.array([0.0, r_hi])
    fluence, filtered = single_scattered_bins(medium, length, r_edges, x_edges, CONE)
    ref_f = _single_annulus(b, a + b, g, length, x, r_lo, r_hi)
    ref_s = b * _single_annulus(b, a + b, g, length, x, r_lo, r_hi, cone=True)
    assert ref_s > 0.0
    assert fluence[-1, 0] == pytest.approx(ref_f, rel=1e-7)
    assert filtered[-1, 0] == pytest.approx(ref_s, rel=1e-7)
    wrong, _ = single_scattered_bins(Medium(a, 1.01 * b, HenyeyGreenstein(g)), length, r_edges, x_edges, CONE)
    assert abs(wrong[-1, 0] / ref_f - 1.0) > 5e-3


# --- energy -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "medium",
    [
        Medium(0.01, 0.2, HenyeyGreenstein(0.9)),
        Medium(0.001, 0.1, HenyeyGreenstein(0.5)),
        Medium(0.005, 0.1, Isotropic()),
    ],
    ids=["hg0.9", "hg0.5", "isotropic"],
)
def test_energy_balance(medium: Medium) -> None:
    """Reflected + transmitted + absorbed = 1 (from the net flux at the faces and the fluence inside)."""
    balance = slab_balance(medium, 184.0, CONE, COARSE)
    total = balance.reflected + balance.transmitted + balance.absorbed
    assert total == pytest.approx(1.0, abs=1e-6)
    assert min(balance.reflected, balance.transmitted, balance.absorbed) > 0.0


def test_energy_balance_fails_without_the_symmetric_kernel_scaling(monkeypatch) -> None:
    """The same balance with the phase kernel left unscaled on the coarse grid misses by > 1e-3."""
    monkeypatch.setattr(transport_angles, "_symmetric_scaling", lambda s, weights: np.ones(weights.size))
    balance = slab_balance(Medium(0.01, 0.2, HenyeyGreenstein(0.9)), 184.0, CONE, COARSE)
    assert abs(balance.reflected + balance.transmitted + balance.absorbed - 1.0) > 1e-3


def test_thick_isotropic_slab_reflects_one_minus_h_sqrt_one_minus_omega() -> None:
    """Semi-infinite plane albedo at normal incidence: ``1 - H(1) sqrt(1 - omega)`` (omega = 0.9, 60 mfp).

    The H solver is checked on Chandrasekhar's moment identity ``int H = (2 / omega)(1 - sqrt(1 - omega))``.
    Measured: the solver's reflectance 4e-8 from 0.414947 (6 nodes per panel; 2 nodes: 7e-5);
    omega = 0.89 at the same extinction is 4.2 % lower.
    """
    omega = 0.9
    h1, moment = _chandrasekhar_h(omega, 1.0)
    assert moment == pytest.approx(2.0 / omega * (1.0 - math.sqrt(1.0 - omega)), rel=1e-9)
    expected = 1.0 - h1 * math.sqrt(1.0 - omega)
    disc = TransportDiscretisation(nodes=6, modes=0)
    balance = slab_balance(Medium((1.0 - omega) * 0.1, omega * 0.1, Isotropic()), 600.0, None, disc)
    assert balance.transmitted < 1e-9
    assert balance.reflected == pytest.approx(expected, rel=1e-6)
    wrong = slab_balance(Medium(0.011, 0.089, Isotropic()), 600.0, None, disc)
    assert abs(wrong.reflected / expected - 1.0) > 1e-2


def test_plane_integrated_fluence_is_k_zero() -> None:
    """The annulus means integrated over the plane give the transform at k = 0 (the Hankel pair).

    Measured at b = 0.2 /mm, x = 90 mm: 5.5 % of the twice-and-more scattered light lies beyond 300 mm,
    0.15 % beyond 600 mm, 1e-6 beyond 1200 mm; out to 1500 mm the sum matches to 1e-5.
    """
    medium = Medium(0.0003, 0.2, HenyeyGreenstein(0.9))
    k, fluence, _ = transport_transform(medium, 184.0, np.array([90.0]), CONE, COARSE, orders="multiple")
    r_edges = np.arange(0.0, 1501.0, 5.0)
    t = transport_tallies(medium, 184.0, r_edges, np.array([90.0 - 1e-3, 90.0 + 1e-3]), CONE, COARSE)
    power = (t.radial_fluence[1, :, 0] - t.single_fluence[:, 0]) * math.pi * np.diff(r_edges**2)
    assert k[0] == 0.0
    assert float(power.sum()) == pytest.approx(fluence[0, 0], rel=1e-4)
    assert float(power[:60].sum()) < 0.99 * fluence[0, 0]  # within 300 mm: visibly short


@pytest.mark.parametrize("point_on_axis", [True, False])
def test_annulus_means_of_a_slowly_decaying_transform(point_on_axis: bool) -> None:
    """A transform cut at the solver's k_max = 20 /mm still gives the annulus means and the rms radius.

    Exact pair: ``F(k) = 1 / sqrt(1 + (k a)^2)`` is the Hankel transform of
    ``exp(-r / a) / (2 pi a r)``, whose power within R is ``1 - exp(-R / a)``; here a = 0.5 mm, so
    F(20 /mm) = 0.1 and most power is in the first 1 mm annulus (like the filtered events near the
    entry at small b). Measured: annuli's power within 4.0e-4 of the exact, rms radius over 500 mm
    -0.45 % (this F still falls as 1/k beyond K, which the point on the axis does not follow). With the
    transform's last value set to zero (so the tail ``F_K J0(K R)`` is not added, as before issue 25's
    fifth pass) 1.5e-3 and -2.1 %, and the check fails.
    """
    a = 0.5
    k = TransportDiscretisation().frequencies(0.05)
    transform = 1.0 / np.sqrt(1.0 + (k * a) ** 2)
    if not point_on_axis:
        transform[-1] = 0.0
    r_edges = np.arange(0.0, 501.0)
    means = transport.annulus_means(k, transform[:, None], r_edges)[:, 0]
    exact = -np.diff(np.exp(-r_edges / a)) / (math.pi * np.diff(r_edges**2))
    rms = RADIAL_STATISTICS["rms_radius"](r_edges, means).value
    rms_exact = RADIAL_STATISTICS["rms_radius"](r_edges, exact).value
    power_error = float(np.max(np.abs(means - exact) * math.pi * np.diff(r_edges**2)))
    assert (power_error < 1e-3 and abs(rms / rms_exact - 1.0) < 1e-2) == point_on_axis, (power_error, rms)


def test_adaptive_modes_match_all_modes() -> None:
    """Fewer modes at low k (``modes_at``) change no bin above 1e-4 of its column's peak by 1e-4.

    Measured with the default discretisation (all 46 x bins to 500 mm): 7e-5 of a bin at b = 0.05 and
    6e-5 at b = 0.2 (g = 0.9), widths within 0.002 %, 2.4-2.7x faster. Here a coarse grid: 6e-7. The
    same comparison between 4 and 12 modes, all at every k, differs by more than 1e-2.
    """
    medium = Medium(0.0003, 0.2, HenyeyGreenstein(0.9))
    r_edges, x_edges = np.arange(0.0, 301.0), np.array([28.0, 32.0, 88.0, 92.0, 178.0, 182.0])
    disc = TransportDiscretisation(nodes=3, modes=12, k_per_decade=6)

    def bins(d: TransportDiscretisation) -> np.ndarray:
        t = transport_tallies(medium, 184.0, r_edges, x_edges, CONE, d)
        return np.concatenate([t.radial_fluence[1], t.radial_slice[1]], axis=1)

    full = bins(replace(disc, adaptive_modes=False))
    used = full >= 1e-4 * full.max(axis=0, keepdims=True)
    assert np.max(np.abs(bins(disc) / full - 1.0)[used]) < 1e-4
    coarse = bins(replace(disc, modes=4, adaptive_modes=False))
    assert np.max(np.abs(coarse / full - 1.0)[used]) > 1e-2


def test_law_scale_multiplies_the_modes_law_below_the_cap() -> None:
    """``law_scale`` 2 solves twice the law's modes wherever ``modes`` does not cap them, and ``refined``
    doubles it with the cap; 0 or 9 is refused. The law at c = 0.1003 /mm, by hand: 4 + 8 log2(1 + k / c)
    = 4, 31.6 and 65.2 at k = 0, 1 and 20 /mm, rounded up; twice that 8, 63.3 and 130.3."""
    k, c = np.array([0.0, 1.0, 20.0]), 0.1003
    base = TransportDiscretisation(modes=256)
    assert base.modes_at(k, c).tolist() == [4, 32, 66]
    assert replace(base, law_scale=2).modes_at(k, c).tolist() == [8, 64, 131]
    assert replace(base, modes=100, law_scale=2).modes_at(k, c).tolist() == [8, 64, 100]
    assert TransportDiscretisation().refined().law_scale == 2
    for scale in (0, 9):
        with pytest.raises(ValueError, match="law_scale"):
            TransportDiscretisation(law_scale=scale)


# --- convergence --------------------------------------------------------------------------------

CONVERGENCE_MEDIUM = Medium(0.0003, 0.05, HenyeyGreenstein(0.5))
CONVERGENCE_BASE = TransportDiscretisation(nodes=3, modes=8)


def _widths(disc: TransportDiscretisation) -> np.ndarray:
    """rms radius, r50 and r90 (mm) of the scattered fluence and filtered events at 60, 120, 180 mm."""
    r_edges = np.arange(0.0, 501.0)
    x_edges = np.array([58.0, 62.0, 118.0, 122.0, 178.0, 182.0])
    t = transport_tallies(CONVERGENCE_MEDIUM, 184.0, r_edges, x_edges, CONE, disc)
    out = []
    for tally in (t.radial_fluence, t.radial_slice):
        for column in (0, 2, 4):
            profile = tally[1, :, column]
            for stat in ("rms_radius", "r50", "r90"):
                out.append(RADIAL_STATISTICS[stat](r_edges, profile).value)
    return np.array(out)


@pytest.fixture(scope="module")
def base_widths() -> np.ndarray:
    return _widths(CONVERGENCE_BASE)


@pytest.mark.parametrize(
    "orders", [("nodes",), ("modes",), ("k_per_decade", "k_per_decade_high"), ("x_nodes",)]
)
def test_widths_converge_when_an_order_is_doubled(orders: tuple[str, ...], base_widths: np.ndarray) -> None:
    """Doubling polar nodes, azimuthal modes, frequencies per decade or x nodes moves no width by 0.1 %.

    Medium b = 0.05 /mm, g = 0.5 (transport depth 4.5 at 180 mm), coarse base (3 nodes per panel, 8
    modes, 8 frequencies per decade; the modes doubled are the cap, so a frequency whose law asks fewer
    keeps them). Measured largest changes: nodes 0.003 %, modes 0.014 %, frequencies 0.022 % (6 per
    decade from 1e-3 /mm: 0.13 %, which fails).
    """
    doubled = _widths(replace(CONVERGENCE_BASE, **{o: 2 * getattr(CONVERGENCE_BASE, o) for o in orders}))
    assert np.max(np.abs(doubled / base_widths - 1.0)) < 1e-3


def test_widths_move_when_the_modes_are_halved(base_widths: np.ndarray) -> None:
    """The same comparison fails for a coarser grid: 4 modes move a width by 0.14 %."""
    halved = _widths(replace(CONVERGENCE_BASE, modes=4))
    assert np.max(np.abs(halved / base_widths - 1.0)) > 1e-3


def _forward_widths(disc: TransportDiscretisation) -> np.ndarray:
    """rms radius, r50 and r90 (mm) of both tallies at 60, 120, 180 mm, b = 0.2 /mm, g = 0.9."""
    r_edges = np.arange(0.0, 501.0)
    x_edges = np.array([58.0, 62.0, 118.0, 122.0, 178.0, 182.0])
    t = transport_tallies(Medium(0.0003, 0.2, HenyeyGreenstein(0.9)), 184.0, r_edges, x_edges, CONE, disc)
    stats = ("rms_radius", "r50", "r90")
    return np.array(
        [
            RADIAL_STATISTICS[s](r_edges, tally[1, :, column]).value
            for tally in (t.radial_fluence, t.radial_slice)
            for column in (0, 2, 4)
            for s in stats
        ]
    )


@pytest.mark.parametrize("capped", [True, False])
def test_polar_nodes_converge_at_g_0_9_with_panels_of_at_most_12_5_degrees(capped: bool, monkeypatch) -> None:
    """Doubling the polar nodes (4 -> 8 per panel, 8 modes) at b = 0.2 /mm, g = 0.9 moves no width by 0.1 %
    with the panels beyond 15 degrees capped at 12.5 degrees, and by more without the cap (one panel
    from 15 to 90 degrees).

    Measured largest changes: capped 0.033 % (events r50 at 120 mm; 0.059 % with the earlier 9
    panels of at most 15 degrees); uncapped 31.8 %. (With panels growing by 1.5 to 90 degrees, the
    first layout: 0.53 %, docs/transport.md.)
    """
    if not capped:
        monkeypatch.setattr(transport, "_WIDEST_PANEL", math.pi)
    base = TransportDiscretisation(nodes=4, modes=8)
    change = np.max(np.abs(_forward_widths(replace(base, nodes=8)) / _forward_widths(base) - 1.0))
    assert (change < 1e-3) == capped, change


# --- the discretisation chosen from the medium ----------------------------------------------------


def test_for_medium_raises_the_orders_only_in_forward_and_thin_media() -> None:
    """The default at g <= 0.9 and b >= 0.4 /mm; 8 polar nodes per panel at g = 0.95; 8 frequencies per
    decade above the split at b < 0.4 /mm (the cost benchmark's b = 0.2); the modes of ``modes_at``'s
    law at the cores' 0.75 /mm below b = 0.17 /mm (29 at b = 0.1, 36 at 0.05, at most 48); the panels
    next to the axis cut for 8 nodes at b < 0.2 /mm and 12 at b < 0.1 /mm, g >= 0.9, unless the
    nodes already put 8 on them."""
    chosen = TransportDiscretisation.for_medium
    assert chosen(Medium(0.0003, 0.4611, HenyeyGreenstein(0.9))) == TransportDiscretisation()
    assert chosen(Medium(0.0003, 1.0, HenyeyGreenstein(0.5))) == TransportDiscretisation()
    benchmark = chosen(Medium(0.0003, 0.2, HenyeyGreenstein(0.9)))
    assert benchmark == TransportDiscretisation(k_per_decade_high=8)
    assert chosen(Medium(0.0003, 1.0, HenyeyGreenstein(0.95))) == TransportDiscretisation(nodes=8)
    expected = {  # (b, g): nodes, modes, axis_split, k_per_decade_high
        (0.17, 0.9): (4, 24, 2, 8),
        (0.1, 0.9): (4, 29, 2, 8),
        (0.1, 0.8): (4, 29, 2, 8),
        (0.05, 0.9): (4, 36, 3, 8),
        (0.05, 0.5): (4, 36, 2, 8),
        (0.01, 0.5): (4, 48, 2, 8),
        (0.01, 0.95): (8, 48, 1, 8),
    }
    for (b, g), orders in expected.items():
        d = chosen(Medium(0.0003, b, HenyeyGreenstein(g)))
        assert (d.nodes, d.modes, d.axis_split, d.k_per_decade_high) == orders, (b, g)
    degrees = np.degrees(transport.polar_panels(CONE, 2))
    assert np.allclose(degrees[:6], [0.0, 2.5, 5.0, 10.0, 15.0, 27.5])


def test_forward_peak_nodes_follow_the_peak_above_g_0_9() -> None:
    """``ceil(0.4 / (1 - |g|))`` above |g| = 0.9 (the width model's grid and ``for_medium`` use it), none
    at or below; a g outside (-1, 1) is refused."""
    nodes = transport.forward_peak_nodes
    assert [nodes(g) for g in (0.5, 0.9, 0.917, 0.935, 0.95, -0.95)] == [0, 0, 5, 7, 8, 8]
    for g in (1.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="g ="):
            nodes(g)


NARROW_MEDIUM = Medium(0.0003, 0.05, HenyeyGreenstein(0.9))
OLD_NARROW = replace(TransportDiscretisation.for_medium(NARROW_MEDIUM), modes=24, axis_split=2)
"""The fifth pass's choice at b = 0.05 /mm, g = 0.9 (24 modes, 8 nodes on the cone)."""


@functools.lru_cache(maxsize=4)
def _narrow_core_fwhms(disc: TransportDiscretisation) -> np.ndarray:
    """Smooth-core FWHMs (mm) at b = 0.05 /mm, g = 0.9: the scattered fluence's at 60 mm (9.8 mm) and
    the filtered events' at 90 mm (5.1 mm), the narrowest cores of the convergence media."""
    r_edges = np.arange(0.0, 501.0)
    t = transport_tallies(NARROW_MEDIUM, 184.0, r_edges, np.array([58.0, 62.0, 88.0, 92.0]), CONE, disc)
    fwhm = RADIAL_STATISTICS["fwhm_smooth"]
    return np.array(
        [fwhm(r_edges, t.radial_fluence[1, :, 0]).value, fwhm(r_edges, t.radial_slice[1, :, 2]).value]
    )


@pytest.mark.slow
@pytest.mark.parametrize("order", ["modes", "axis_split"])
@pytest.mark.parametrize("chosen", [True, False])
def test_narrow_cores_converge_with_the_chosen_modes_and_axis_nodes(order: str, chosen: bool) -> None:
    """At b = 0.05 /mm, g = 0.9 doubling the azimuthal modes (36 -> 72) or the nodes next to the axis
    (``axis_split`` 3 -> 6) of ``for_medium``'s discretisation moves neither core FWHM by 0.1 %;
    doubling them from the fifth pass's choice (24 modes, ``axis_split`` 2) does.

    Doubled here is the cap ``modes``, not ``law_scale``. Measured (studies/transport_convergence.py,
    whose "modes x2" then doubled the cap only: the same solves): chosen, modes 0.034 / 0.016 %
    (fluence / events), axis 0.002 / 0.014 %; the old choice, modes 24 -> 48 0.203 % (fluence), axis
    2 -> 3 0.197 % (events). The doubled solves cost about 3x the chosen one (127 s at a load of 5);
    the old choice's two cases took 212 s at a load of 5.
    """
    base = TransportDiscretisation.for_medium(NARROW_MEDIUM) if chosen else OLD_NARROW
    doubled = replace(base, **{order: 2 * getattr(base, order)})
    change = np.max(np.abs(_narrow_core_fwhms(doubled) / _narrow_core_fwhms(base) - 1.0))
    assert (change < 1e-3) == chosen, change


def _g95_widths(disc: TransportDiscretisation) -> np.ndarray:
    """rms radius, r50 and r90 (mm) of both tallies at 60, 120, 180 mm, b = 1 /mm, g = 0.95, 4 modes."""
    r_edges = np.arange(0.0, 501.0)
    x_edges = np.array([58.0, 62.0, 118.0, 122.0, 178.0, 182.0])
    medium = Medium(0.0003, 1.0, HenyeyGreenstein(0.95))
    t = transport_tallies(medium, 184.0, r_edges, x_edges, CONE, replace(disc, modes=4))
    return np.array(
        [
            RADIAL_STATISTICS[s](r_edges, tally[1, :, column]).value
            for tally in (t.radial_fluence, t.radial_slice)
            for column in (0, 2, 4)
            for s in ("rms_radius", "r50", "r90")
        ]
    )


@pytest.mark.slow
@pytest.mark.parametrize("chosen", [True, False])
def test_polar_nodes_converge_at_g_0_95_with_the_chosen_nodes(chosen: bool) -> None:
    """At b = 1 /mm, g = 0.95 (4 modes, to be cheap) doubling the polar nodes of ``for_medium``'s
    discretisation (8 -> 16 per panel) moves no width by 0.1 %; doubling the default's (4 -> 8) does.

    Measured: 8 -> 16 0.006 %, 4 -> 8 0.33 % (events r50 at 60 mm); 4, 10 and 36 s under a load of 6.
    """
    medium = Medium(0.0003, 1.0, HenyeyGreenstein(0.95))
    base = TransportDiscretisation.for_medium(medium) if chosen else TransportDiscretisation()
    change = np.max(np.abs(_g95_widths(replace(base, nodes=2 * base.nodes)) / _g95_widths(base) - 1.0))
    assert (change < 1e-3) == chosen, change


def _paired_system(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A complex 12 x 12 matrix whose columns are 4 real ones and 4 conjugate pairs, a real right-hand
    side, and the pairs' first columns."""
    rng = np.random.default_rng(seed)
    first = np.array([4, 6, 8, 10])
    matrix = rng.standard_normal((12, 12)).astype(complex)
    matrix[:, first] += 1j * rng.standard_normal((12, first.size))
    matrix[:, first + 1] = np.conj(matrix[:, first])
    return matrix, rng.standard_normal(12), first


@pytest.mark.parametrize("seed", range(5))
def test_paired_solve_is_the_complex_solve(seed: int) -> None:
    """The boundary systems solved as real ones in (Re, Im) of the paired unknowns (issue 25's sixth
    pass) give numpy's complex solve; for a matrix whose second columns are not the conjugates (off by
    1e-2) they do not."""
    matrix, rhs, first = _paired_system(seed)
    expected = np.linalg.solve(matrix, rhs)
    assert np.allclose(transport._solve_paired(matrix, rhs, first), expected, rtol=1e-10, atol=1e-12)
    unpaired = matrix.copy()
    unpaired[:, first + 1] += 1e-2
    assert not np.allclose(
        transport._solve_paired(unpaired, rhs, first), np.linalg.solve(unpaired, rhs), rtol=1e-4
    )


def test_conjugate_pairs_refuse_a_mode_that_does_not_decay() -> None:
    """A real eigenvalue of (X - Y)(X + Y) at or below 0 has no decaying rate: refused, not solved."""
    lam2 = np.array([2.0 + 1.0j, 2.0 - 1.0j, 0.5 + 0.0j])
    rates, first = transport._conjugate_pairs(lam2)
    assert first.tolist() == [0] and np.all(rates.real > 0)
    with pytest.raises(RuntimeError, match="not positive"):
        transport._conjugate_pairs(np.array([2.0 + 1.0j, 2.0 - 1.0j, -0.5 + 0.0j]))
