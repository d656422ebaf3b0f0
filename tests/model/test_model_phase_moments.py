"""Eq. 2 (<theta^2>) and the mean cosine: the paper's 0.24, analytic values and independent quadrature."""

from __future__ import annotations

import math

import pytest
from _model_reference import (
    hg_pdf,
    mean_square_angle_by_parts,
    mean_square_angle_inverse_cdf,
    sphere_integral,
)

from mspsf.model import mean_cosine, mean_square_angle
from mspsf.scene import HenyeyGreenstein, Isotropic

G_GRID = [-0.99, -0.9, -0.5, -0.1, 0.05, 0.3, 0.5, 0.8, 0.9, 0.95, 0.99, 0.995, 0.999]


def test_hg_09_matches_paper() -> None:
    value = mean_square_angle(HenyeyGreenstein(0.9))
    assert round(value, 2) == 0.24  # the paper's value (section 3.3)
    # 0.24333 to 5 digits: the inverse-CDF and by-parts quadratures below (docs/model.md, Symbols)
    assert abs(value - mean_square_angle_inverse_cdf(0.9)) < 5e-6 and abs(value - 0.24333) < 5e-6
    assert abs(value - 2 * (1 - 0.9)) > 0.04  # it is not the small-angle estimate 2 (1 - g) = 0.2


def test_isotropic_is_analytic() -> None:
    expected = (math.pi**2 - 4.0) / 2.0  # (1/2) int_0^pi theta^2 sin(theta) dtheta
    assert mean_square_angle(Isotropic()) == pytest.approx(expected, rel=1e-15)
    by_quadrature = sphere_integral(lambda t: t * t / (4 * math.pi), 0.0)
    assert mean_square_angle(Isotropic()) == pytest.approx(by_quadrature, rel=1e-12)


def test_hg_zero_is_isotropic() -> None:
    assert mean_square_angle(HenyeyGreenstein(0.0)) == pytest.approx((math.pi**2 - 4) / 2, rel=1e-13)


@pytest.mark.parametrize("g", G_GRID)
def test_hg_against_inverse_cdf_quadrature(g: float) -> None:
    assert mean_square_angle(HenyeyGreenstein(g)) == pytest.approx(mean_square_angle_inverse_cdf(g), rel=1e-9)


@pytest.mark.parametrize("g", [-0.9, -0.5, 0.5, 0.9, 0.99, 0.999])
def test_hg_against_integration_by_parts(g: float) -> None:
    assert mean_square_angle(HenyeyGreenstein(g)) == pytest.approx(mean_square_angle_by_parts(g), rel=1e-9)


def test_cached_per_phase() -> None:
    first = mean_square_angle(HenyeyGreenstein(0.77))
    assert mean_square_angle(HenyeyGreenstein(0.77)) == first  # equal (hashable) phases share the value


@pytest.mark.parametrize("g", [-0.99, -0.3, 0.0, 0.6, 0.9, 0.999])
def test_mean_cosine_is_g_by_quadrature(g: float) -> None:
    by_quadrature = sphere_integral(lambda t: math.cos(t) * hg_pdf(math.cos(t), g), g)
    assert mean_cosine(HenyeyGreenstein(g)) == g
    assert mean_cosine(HenyeyGreenstein(g)) == pytest.approx(by_quadrature, rel=1e-9, abs=1e-12)


def test_mean_cosine_isotropic() -> None:
    assert mean_cosine(Isotropic()) == 0.0
