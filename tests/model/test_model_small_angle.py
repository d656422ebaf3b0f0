"""The small-angle approximation against its closed forms (mspsf.model.small_angle).

Independent sources: for the planar Gaussian phase function P~(nu) = exp(-m nu^2 / 4), whose
depth-averaged transform is sqrt(pi) erf(u sqrt(m) / 2) / (u sqrt(m)), whose once-scattered
irradiance is e^{-cz} b erfc(r / (sqrt(m) z)) / (2 sqrt(pi m) r) and whose twice-scattered one is a
1-D integral of the exponential integral (written out below); for every phase function the powers
(e^{-az} in all) and the second moment <rho^2> = b <theta^2> z^3 / 3 with <theta^2> the eq. 2 moment
of mspsf.model.phase_moments; for HG the transform by scipy's adaptive quadrature of J0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, special

from mspsf.model import mean_square_angle
from mspsf.model.small_angle import (
    GaussianSmallAngle,
    axis_mean,
    beam_spread,
    depth_averaged_transform,
    encircled_power,
    encircled_radius,
    planar_mean_square_angle,
    rectangle_mean,
    second_moment_radius,
)
from mspsf.scene import HenyeyGreenstein, Isotropic, Medium

M = 0.01  # rad^2, the Gaussian's <theta^2>


def _medium(a: float, b: float, phase) -> Medium:
    medium = Medium(a, b, HenyeyGreenstein(0.9))
    object.__setattr__(medium, "phase", phase)  # the Gaussian is a model-only phase function
    return medium


def _gaussian_g(u, m):
    s = u * math.sqrt(m)
    return math.sqrt(math.pi) * special.erf(s / 2) / s


def test_gaussian_transform_closed_form():
    u = np.geomspace(1e-3, 1e3, 25)
    np.testing.assert_allclose(
        depth_averaged_transform(GaussianSmallAngle(M), u), _gaussian_g(u, M), rtol=1e-8
    )
    # a 1 % wider Gaussian differs by far more than the tolerance where G has fallen
    assert np.max(np.abs(_gaussian_g(u, 1.01 * M) / _gaussian_g(u, M) - 1)) > 1e-3


def _gaussian_once(r, a, b, z, m):
    return (
        math.exp(-(a + b) * z) * b * special.erfc(r / (math.sqrt(m) * z)) / (2 * math.sqrt(math.pi * m) * r)
    )


def test_gaussian_once_scattered_closed_form():
    a, b, z = 0.001, 0.05, 120.0
    r = np.geomspace(0.01, 4.0 * math.sqrt(M) * z, 40)
    spread = beam_spread(_medium(a, b, GaussianSmallAngle(M)), z, r)
    expected = _gaussian_once(r, a, b, z, M)
    np.testing.assert_allclose(spread.once, expected, rtol=1e-6, atol=1e-9 * expected.max())
    wrong = _gaussian_once(r, a, b, z, 1.02 * M)
    assert np.max(np.abs(spread.once / wrong - 1)) > 1e-2


def _gaussian_twice(r, a, b, z, m):
    """Two events at depths t1 < t2: a Gaussian of variance m (s1^2 + s2^2) / 2 per coordinate
    (s = z - t); over the square [0, z]^2 in polar coordinates the radial integral is
    exp1(r^2 / (m rho_max^2)) / (2 pi m)."""

    def at(radius):
        def integrand(phi):
            rho_max = z / max(math.cos(phi), math.sin(phi))
            return special.exp1(radius**2 / (m * rho_max**2)) / (2 * math.pi * m)

        value, _ = integrate.quad(integrand, 0.0, math.pi / 2, points=[math.pi / 4], epsabs=0, epsrel=1e-10)
        return math.exp(-(a + b) * z) * b * b / 2 * value

    return np.array([at(v) for v in r])


def test_gaussian_twice_scattered_is_the_small_depth_limit_of_the_rest():
    a, b, z = 0.0, 1e-4, 100.0  # tau = 0.01: the rest is twice-scattered up to O(tau)
    r = np.geomspace(0.05, 2.5 * math.sqrt(M) * z, 12)
    spread = beam_spread(_medium(a, b, GaussianSmallAngle(M)), z, r)
    np.testing.assert_allclose(spread.multiple, _gaussian_twice(r, a, b, z, M), rtol=3 * b * z)
    assert np.max(np.abs(spread.multiple / _gaussian_twice(r, a, b, z, 1.05 * M) - 1)) > 3 * b * z


def test_hg_transform_matches_adaptive_quadrature():
    """G(u) = (1/u) int_0^u P~(v) dv with P~ by scipy.integrate.quad of J0 (sphere-preserving density)."""
    phase = HenyeyGreenstein(0.9)

    def density(t):
        return phase.pdf(np.cos(t)) * np.sinc(t / math.pi)

    def transform(v):
        value, _ = integrate.quad(
            lambda t: 2 * math.pi * density(t) * special.j0(v * t) * t,
            0,
            math.pi,
            limit=400,
            points=[0.1, 0.5],
        )
        return value

    for u in (0.5, 5.0, 30.0):
        expected = integrate.quad(transform, 0, u, limit=200)[0] / u
        assert float(depth_averaged_transform(phase, u)) == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize("phase", [HenyeyGreenstein(0.9), HenyeyGreenstein(0.5), Isotropic()])
@pytest.mark.parametrize("b", [0.01, 0.3])
def test_power_is_conserved(phase, b):
    a, z = 0.0003, 120.0
    medium = Medium(a, b, phase)
    once, rest = encircled_power(medium, z, [50.0 * z])
    tau = b * z
    assert float(once[0]) == pytest.approx(tau * math.exp(-(a + b) * z), rel=1e-7)
    assert float(rest[0]) == pytest.approx(math.exp(-a * z) - math.exp(-(a + b) * z) * (1 + tau), rel=1e-6)
    # the same from the irradiance itself
    r = np.geomspace(1e-5 * z, 30.0 * z, 8000)  # misses < 1e-4 near the axis (the 1/r cusp)
    spread = beam_spread(medium, z, r)
    total = integrate.trapezoid(2 * math.pi * r * r * spread.scattered, np.log(r)) + spread.uncollided
    assert total == pytest.approx(math.exp(-a * z), rel=1e-4)


@pytest.mark.parametrize(
    ("phase", "b", "z"),
    [(HenyeyGreenstein(0.9), 0.05, 120.0), (HenyeyGreenstein(0.7), 0.3, 60.0), (Isotropic(), 0.01, 100.0)],
)
def test_second_moment_closed_form(phase, b, z):
    """<rho^2> over all photons (uncollided included, a = 0) = b <theta^2> z^3 / 3, eq. 2's <theta^2>."""
    medium = Medium(0.0, b, phase)
    r = np.geomspace(1e-4 * z, 30.0 * z, 20000)
    spread = beam_spread(medium, z, r)
    moment = integrate.trapezoid(2 * math.pi * r**4 * spread.scattered, np.log(r))
    expected = b * mean_square_angle(phase) * z**3 / 3
    assert moment == pytest.approx(expected, rel=2e-3)
    assert float(second_moment_radius(medium, z, scattered_only=False)) ** 2 == pytest.approx(
        expected, rel=1e-10
    )
    scattered = float(second_moment_radius(medium, z)) ** 2
    assert scattered == pytest.approx(expected / -math.expm1(-b * z), rel=1e-10)


def test_planar_reading_has_the_larger_moment():
    """angles="planar" keeps P per unit planar area: its <theta^2> is not eq. 2's (0.5238 for g = 0.9)."""
    phase = HenyeyGreenstein(0.9)
    assert planar_mean_square_angle(phase) == pytest.approx(mean_square_angle(phase), rel=1e-10)
    planar = planar_mean_square_angle(phase, "planar")
    expected = (
        integrate.quad(lambda t: phase.pdf(np.cos(t)) * t**3, 0, math.pi, points=[0.1])[0]
        / integrate.quad(lambda t: phase.pdf(np.cos(t)) * t, 0, math.pi, points=[0.1])[0]
    )
    assert planar == pytest.approx(expected, rel=1e-8)


def test_rectangle_mean_matches_direct_integration():
    """Bin means against scipy's dblquad of the point values (polar about the axis for the central bin)."""
    medium = Medium(0.0003, 0.05, HenyeyGreenstein(0.9))
    z = 80.0

    def point(radius):
        return float(beam_spread(medium, z, [radius]).scattered[0])

    def cartesian(z0, z1):
        return integrate.dblquad(lambda zz, yy: point(math.hypot(yy, zz)), -2.0, 2.0, z0, z1, epsrel=1e-7)[0]

    def central():  # |y| < 2, |z| < 0.5 in polar coordinates; the disc r < 1e-3 from the encircled power
        inner = 1e-3
        edge = math.atan2(0.5, 2.0)

        def reach(phi):
            return min(2.0 / abs(math.cos(phi)), 0.5 / abs(math.sin(phi)) if math.sin(phi) else math.inf)

        value = 0.0
        for lo, hi in ((0.0, edge), (edge, math.pi / 2)):
            value += integrate.dblquad(lambda r, phi: point(r) * r, lo, hi, inner, reach, epsrel=1e-8)[0]
        once, rest = encircled_power(medium, z, [inner])
        return 4 * value + float(once[0] + rest[0])

    got = rectangle_mean(medium, z, (-2.0, 2.0), [0.0, 3.0, 40.0], 1.0)
    assert got[0] == pytest.approx(central() / 4.0, rel=1e-5)
    assert got[1] == pytest.approx(cartesian(2.5, 3.5) / 4.0, rel=1e-5)
    assert got[2] == pytest.approx(cartesian(39.5, 40.5) / 4.0, rel=1e-5)
    assert got[1] != pytest.approx(cartesian(2.6, 3.6) / 4.0, rel=1e-3)  # a bin shifted by 0.1 mm


def test_encircled_radius_and_axis_mean():
    medium = Medium(0.0003, 0.2, HenyeyGreenstein(0.9))
    z = 100.0
    r50, r90 = encircled_radius(medium, z, 0.5), encircled_radius(medium, z, 0.9)
    once, rest = encircled_power(medium, z, [r50, r90, 50 * z])
    total = once[2] + rest[2]
    assert (once[0] + rest[0]) / total == pytest.approx(0.5, abs=1e-8)
    assert (once[1] + rest[1]) / total == pytest.approx(0.9, abs=1e-8)
    # the axis tally's reading: uncollided e^{-cz} plus the scattered power within 1 mm, over pi
    o, m = encircled_power(medium, z, [1.0])
    expected = (math.exp(-medium.extinction * z) + o[0] + m[0]) / math.pi
    assert float(axis_mean(medium, z, 1.0)[0]) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda m: beam_spread(m, 100.0, [0.0]), "r = 0.0"),
        (lambda m: beam_spread(m, 0.0, [1.0]), "depth"),
        (lambda m: beam_spread(m, 100.0, [1.0], angles="flat"), "angles"),
        (lambda m: beam_spread(m, 100.0, [1e-4]), "outside the valid range"),
        (lambda m: encircled_radius(m, 100.0, 1.5), "fraction"),
        (lambda m: GaussianSmallAngle(0.5), "mean_square_angle"),
    ],
)
def test_bad_input_raises(call, match):
    with pytest.raises(ValueError, match=match):
        call(Medium(0.0003, 0.05, HenyeyGreenstein(0.9)))
