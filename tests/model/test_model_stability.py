"""Numerical stability of the closed forms over extreme inputs (hypothesis, log-uniform draws).

Ranges: coefficients 0 or 1e-12 ... 1e6 /mm, S 0 or 1e-6 ... 1e7 mm, <theta^2> 1e-8 ... pi^2.
Every evaluation runs with floating-point overflow / invalid / divide-by-zero turned into errors.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mspsf.model import (
    beer_lambert,
    ms_phase,
    ms_phase_norm,
    spread_fwhm,
    spread_fwhm_coefficients,
    spread_variance,
    spread_variance_coefficients,
    spread_variance_optical_coefficients,
)
from mspsf.scene import HenyeyGreenstein, Medium

SETTINGS = settings(max_examples=150, deadline=None)
ULP_SLACK = 1e-12  # monotonicity is checked up to this relative round-off


def log_uniform(lo: float, hi: float, zero: bool = True) -> st.SearchStrategy[float]:
    draws = st.floats(math.log10(lo), math.log10(hi)).map(lambda e: float(10.0**e))
    return st.one_of(st.just(0.0), draws) if zero else draws


coefficient = log_uniform(1e-12, 1e6)
length = log_uniform(1e-6, 1e7)
theta2 = log_uniform(1e-8, math.pi**2, zero=False)
form = st.sampled_from(["paper", "tanh"])
correction = st.sampled_from([2.0 / 3.0, 1.0])


def strict():
    return np.errstate(over="raise", invalid="raise", divide="raise")


def _ok(x: np.ndarray) -> bool:
    x = np.asarray(x)
    return x.dtype == np.float64 and bool(np.all(np.isfinite(x)) and np.all(x >= 0))


@SETTINGS
@given(S=length, a=coefficient, b=coefficient, t2=theta2, form=form, corr=correction)
def test_variance_finite_nonnegative(S, a, b, t2, form, corr) -> None:
    with strict():
        assert _ok(spread_variance_coefficients(S, a, b, t2, corr, form))
        assert _ok(spread_fwhm_coefficients(S, a, b, t2, 8.0, corr, form))
        assert _ok(spread_variance_optical_coefficients(S, a, b, t2, corr))  # S as an optical path


@SETTINGS
@given(S=st.lists(length, min_size=2, max_size=6), a=coefficient, b=coefficient, t2=theta2, form=form)
def test_variance_non_decreasing_in_S(S, a, b, t2, form) -> None:
    S = np.sort(np.array(S))
    with strict():
        w2 = spread_variance_coefficients(S, a, b, t2, form=form)
        ell = spread_variance_optical_coefficients(S, a, b, t2)
        fwhm = spread_fwhm_coefficients(S, a, b, t2, form=form)
    for values in (w2, ell, fwhm):
        assert np.all(values[1:] >= values[:-1] * (1 - ULP_SLACK))


@SETTINGS
@given(S=length, a=st.lists(coefficient, min_size=2, max_size=6), b=coefficient, t2=theta2, form=form)
def test_variance_non_increasing_in_absorption(S, a, b, t2, form) -> None:
    a = np.sort(np.array(a))
    with strict():
        w2 = spread_variance_coefficients(S, a, b, t2, form=form)
        ell = spread_variance_optical_coefficients(S, a, b, t2)
    for values in (w2, ell):
        assert np.all(values[1:] <= values[:-1] * (1 + ULP_SLACK))


@SETTINGS
@given(S=length, a=coefficient, b=coefficient, g=st.floats(-0.99, 0.999))
def test_medium_wrappers_finite(S, a, b, g) -> None:
    m = Medium(a, b, HenyeyGreenstein(g))
    with strict():
        assert _ok(spread_variance(S, m))
        assert _ok(spread_variance(S, m, form="tanh"))
        assert _ok(spread_fwhm(S, m))
        out = beer_lambert(S, m)
        assert _ok(out) and out <= 1.0


@settings(max_examples=60, deadline=None)
@given(ell=log_uniform(1e-12, 1e6), g=st.floats(-0.99, 0.999), theta=st.floats(0.0, math.pi))
def test_ms_phase_finite_positive(ell, g, theta) -> None:
    phase = HenyeyGreenstein(g)
    with strict():
        norm = ms_phase_norm(ell, phase)
        value = ms_phase(ell, theta, phase)
    assert np.isfinite(norm) and norm > 0
    assert np.isfinite(value) and value > 0
