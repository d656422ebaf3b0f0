"""Eq. 1 / eq. 18 / FWHM: limits, the 2/3 factor, the tanh form, identities and the 8/b shift.

Expected values come from the formulas' limits (written out here), formulas written out in the tests
(eq. 18, the tanh form), or the paper's other printed form of eq. 1 (_model_reference.eq1_raw); never
from the code's own output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from _model_reference import eq1_raw

from mspsf.model import (
    FWHM_FACTOR,
    mean_square_angle,
    paper_long_limit,
    paper_short_limit,
    spread_fwhm,
    spread_fwhm_coefficients,
    spread_variance,
    spread_variance_coefficients,
    spread_variance_optical,
    spread_variance_optical_coefficients,
    tessendorf_long_limit,
    tessendorf_short_limit,
)
from mspsf.scene import HenyeyGreenstein, Isotropic, Medium

A, B, THETA2 = 0.002, 0.4611, 0.2433  # 1/mm, 1/mm, rad^2
L = 1.0 / math.sqrt(A * B * THETA2)  # diffusive path length, mm
FIG4 = Medium(absorption=0.0003, scattering=0.4611, phase=HenyeyGreenstein(0.9))


def _w2(S, correction=1.0, form="paper"):
    return spread_variance_coefficients(S, A, B, THETA2, correction=correction, form=form)


def _decreasing_until_roundoff(errors: np.ndarray, floor: float = 1e-13) -> bool:
    """Strictly decreasing while the error is above the round-off floor, and never above it after."""
    above = errors > floor
    last = int(np.argmin(above)) if not above.all() else errors.size
    return bool(np.all(np.diff(errors[:last]) < 0) and np.all(errors[last:] <= floor))


# --- limits -------------------------------------------------------------------------------------


@pytest.mark.parametrize("form", ["paper", "tanh"])
@pytest.mark.parametrize("correction", [1.0, 2.0 / 3.0])
def test_short_limit_approached(form: str, correction: float) -> None:
    S = L * np.logspace(-1, -5, 5)  # S / l = 0.1 ... 1e-5
    limit = correction * B * THETA2 * S**3 / 16
    errors = np.abs(_w2(S, correction, form) / limit - 1)
    assert _decreasing_until_roundoff(errors)
    assert errors[-1] < 1e-6


@pytest.mark.parametrize("form", ["paper", "tanh"])
@pytest.mark.parametrize("correction", [1.0, 2.0 / 3.0])
def test_long_limit_approached(form: str, correction: float) -> None:
    S = L * np.logspace(1, 8, 8)  # S / l = 10 ... 1e8
    limit = correction * 3 * S / (4 * A)
    errors = np.abs(_w2(S, correction, form) / limit - 1)
    assert _decreasing_until_roundoff(errors)
    assert errors[-1] < 1e-6


def test_no_absorption_is_the_short_limit_everywhere() -> None:
    S = np.logspace(-3, 7, 11)
    for form in ("paper", "tanh"):
        w2 = spread_variance_coefficients(S, 0.0, B, THETA2, correction=1.0, form=form)
        np.testing.assert_allclose(w2, B * THETA2 * S**3 / 16, rtol=1e-14)


def test_two_thirds_makes_paper_limits_tessendorfs() -> None:
    m = Medium(0.002, 0.4611, HenyeyGreenstein(0.9))
    ell2 = 1.0 / (m.absorption * m.scattering * mean_square_angle(m.phase))
    short, long = math.sqrt(ell2) * 1e-5, math.sqrt(ell2) * 1e5
    assert spread_variance(short, m) == pytest.approx(float(tessendorf_short_limit(short, m)), rel=1e-6)
    assert spread_variance(long, m) == pytest.approx(float(tessendorf_long_limit(long, m)), rel=1e-6)
    assert spread_variance(short, m, correction=1.0) == pytest.approx(
        float(paper_short_limit(short, m)), 1e-6
    )
    assert spread_variance(long, m, correction=1.0) == pytest.approx(float(paper_long_limit(long, m)), 1e-6)


def test_limit_functions_are_the_formulas() -> None:
    m = Medium(0.002, 0.4611, HenyeyGreenstein(0.9))
    t2 = mean_square_angle(m.phase)
    ell2 = 1.0 / (m.absorption * m.scattering * t2)
    S = np.array([0.0, 1.0, 50.0, 1e4])
    np.testing.assert_allclose(paper_short_limit(S, m), m.scattering * t2 * S**3 / 16, rtol=1e-15)
    np.testing.assert_allclose(tessendorf_short_limit(S, m), m.scattering * t2 * S**3 / 24, rtol=1e-15)
    np.testing.assert_allclose(paper_long_limit(S, m), 0.75 * t2 * m.scattering * S * ell2, rtol=1e-13)
    np.testing.assert_allclose(tessendorf_long_limit(S, m), m.scattering * t2 * S * ell2 / 2, rtol=1e-13)
    np.testing.assert_allclose(tessendorf_short_limit(S, m), paper_short_limit(S, m) * 2 / 3, rtol=1e-15)


def test_long_limits_without_absorption_are_infinite() -> None:
    m = Medium(0.0, 0.5, Isotropic())
    for limit in (paper_long_limit, tessendorf_long_limit):
        out = limit(np.array([0.0, 1.0, 1e7]), m)
        assert out[0] == 0.0 and np.all(np.isinf(out[1:]))
    assert np.all(np.isfinite(spread_variance(np.array([1.0, 1e7]), m)))


# --- eq. 1 itself -------------------------------------------------------------------------------


def test_paper_form_is_the_papers_first_form_of_eq1() -> None:
    S = np.logspace(-2, 5, 15)
    np.testing.assert_allclose(_w2(S, 1.0), eq1_raw(S, A, B, THETA2), rtol=1e-13)
    np.testing.assert_allclose(_w2(S, 2 / 3), 2 / 3 * eq1_raw(S, A, B, THETA2), rtol=1e-13)


def test_medium_wrapper_uses_eq2() -> None:
    S = np.array([1.0, 30.0, 184.0])
    t2 = mean_square_angle(FIG4.phase)
    expected = eq1_raw(S, FIG4.absorption, FIG4.scattering, t2) * 2 / 3
    np.testing.assert_allclose(spread_variance(S, FIG4), expected, rtol=1e-13)


def test_tanh_form_is_its_formula() -> None:
    # in the range 0.5 <= S / (2 l) <= 40 the direct formula has no harmful cancellation
    S = 2 * L * np.linspace(0.5, 40.0, 50)
    direct = (3 / (2 * A)) * (S / 2 - L * np.tanh(S / (2 * L)))
    np.testing.assert_allclose(_w2(S, 1.0, "tanh"), direct, rtol=1e-12)


def test_tanh_form_small_argument_series() -> None:
    # z - tanh z = z^3/3 - 2 z^5/15 + 17 z^7/315 - ...; w^2 = (3/(2a)) l (z - tanh z), z = S / (2 l)
    z = np.array([1e-6, 1e-4, 1e-3, 1e-2])
    S = 2 * L * z
    series = (3 / (2 * A)) * L * (z**3 / 3 - 2 * z**5 / 15 + 17 * z**7 / 315)
    np.testing.assert_allclose(_w2(S, 1.0, "tanh"), series, rtol=1e-13)


def test_tanh_form_continuous_at_series_switch() -> None:
    z = 2.0 * np.array([1 - 1e-12, 1.0, 1 + 1e-12])  # the implementation switches at z = 2
    w2 = _w2(2 * L * z, 1.0, "tanh")
    np.testing.assert_allclose(w2, w2[1], rtol=1e-11)


def test_tanh_vs_paper_max_difference() -> None:
    x = np.logspace(-2, 4, 60001)  # S / l
    paper, tanh = _w2(x * L, 1.0, "paper"), _w2(x * L, 1.0, "tanh")
    difference = np.abs(tanh - paper) / paper
    i = int(np.argmax(difference))
    # docs/model.md: "at most about 12 %"; the two forms written out, in units of l / a with x = S / l:
    # eq. 1 is x^3 / (16 (1 + x^2 / 12)), the tanh form (3/2) (x/2 - tanh(x/2))
    written_paper = x**3 / (16 * (1 + x**2 / 12))
    written_tanh = 1.5 * (x / 2 - np.tanh(x / 2))
    written = np.abs(written_tanh - written_paper) / written_paper
    assert difference[i] == pytest.approx(written.max(), rel=1e-6)
    assert 0.10 <= difference[i] <= 0.13
    assert 5.0 <= x[i] <= 8.0
    assert difference[0] < 1e-4 and difference[-1] < 1e-3


# --- eq. 18 -------------------------------------------------------------------------------------


@pytest.mark.parametrize("correction", [2.0 / 3.0, 1.0, 0.3])
def test_eq18_is_b2_times_eq1(correction: float) -> None:
    ell = np.array([0.0, 0.1, 1.0, 46.11, 1e3, 1e5])
    optical = spread_variance_optical(ell, FIG4, correction)
    b = FIG4.scattering
    np.testing.assert_allclose(optical, b**2 * spread_variance(ell / b, FIG4, correction), rtol=1e-13)


def test_eq18_default_is_papers_form() -> None:
    ell = np.array([0.5, 8.0, 100.0, 3e3])
    t2 = mean_square_angle(FIG4.phase)
    ratio = FIG4.absorption / FIG4.scattering
    expected = t2 * ell**3 / (24 * (1 + t2 * ratio * ell**2 / 12))  # the paper's eq. 18 (section 4.5)
    np.testing.assert_allclose(spread_variance_optical(ell, FIG4), expected, rtol=1e-13)


def test_eq18_without_scattering_or_absorption() -> None:
    ell = np.array([0.0, 1.0, 10.0])
    # b = 0 < a: a/b infinite, the limit is 0
    np.testing.assert_array_equal(spread_variance_optical_coefficients(ell, 0.1, 0.0, 0.24), 0.0)
    # a = 0 (with or without b): the no-absorption value theta2 ell^3 / 24
    for b in (0.0, 0.5):
        out = spread_variance_optical_coefficients(ell, 0.0, b, 0.24)
        np.testing.assert_allclose(out, 0.24 * ell**3 / 24, rtol=1e-15)


# --- FWHM ---------------------------------------------------------------------------------------


def test_fwhm_factor() -> None:
    assert pytest.approx(2.35482, abs=5e-6) == FWHM_FACTOR


def test_fwhm_zero_before_shift_then_gaussian() -> None:
    b = FIG4.scattering
    start = 8.0 / b
    before = np.array([0.0, 1.0, start / 2, start])
    np.testing.assert_array_equal(spread_fwhm(before, FIG4), 0.0)
    after = start + np.array([0.5, 10.0, 100.0, 166.0])
    t2 = mean_square_angle(FIG4.phase)
    w2 = 2 / 3 * eq1_raw(after - start, FIG4.absorption, b, t2)
    np.testing.assert_allclose(spread_fwhm(after, FIG4), 2.35482 * np.sqrt(w2), rtol=1e-5)


def test_fwhm_shift_and_form_options() -> None:
    S = np.array([1.0, 20.0, 184.0])
    np.testing.assert_allclose(
        spread_fwhm(S, FIG4, shift=0.0, form="tanh"),
        FWHM_FACTOR * np.sqrt(spread_variance(S, FIG4, form="tanh")),
        rtol=1e-14,
    )
    np.testing.assert_allclose(
        spread_fwhm(S + 2.0 / FIG4.scattering, FIG4, shift=2.0, correction=1.0),
        FWHM_FACTOR * np.sqrt(spread_variance(S, FIG4, correction=1.0)),
        rtol=1e-12,
    )


def test_fwhm_without_scattering_is_zero() -> None:
    m = Medium(0.01, 0.0, HenyeyGreenstein(0.9))
    np.testing.assert_array_equal(spread_fwhm(np.array([0.0, 10.0, 1e7]), m), 0.0)
    np.testing.assert_array_equal(spread_fwhm_coefficients([5.0, 50.0], 0.0, 0.0, 0.24), 0.0)


# --- arrays -------------------------------------------------------------------------------------


def test_broadcasting_over_coefficients() -> None:
    S = np.array([1.0, 10.0, 100.0])[:, None]
    a = np.array([0.0, 1e-3, 1e-1])
    b = np.array([[0.1], [0.5], [2.0]])[:, :, None]
    out = spread_variance_coefficients(S, a, b, THETA2)
    assert out.shape == (3, 3, 3) and out.dtype == np.float64
    for i in range(3):
        for j in range(3):
            for k in range(3):
                expected = 2 / 3 * eq1_raw(S[j, 0], a[k], b[i, 0, 0], THETA2)
                assert out[i, j, k] == pytest.approx(float(expected), rel=1e-13)


def test_scalar_in_scalar_out() -> None:
    out = spread_variance(10.0, FIG4)
    assert isinstance(out, np.float64)
    assert spread_variance(np.array([10.0]), FIG4).shape == (1,)
    assert spread_variance(0.0, FIG4) == 0.0
