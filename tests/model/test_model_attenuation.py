"""Attenuation closed forms at hand-computed points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mspsf.model import beer_lambert, diffusion_attenuation, effective_attenuation
from mspsf.scene import HenyeyGreenstein, Isotropic, Medium

DENSE = Medium(absorption=0.0003, scattering=0.4611, phase=HenyeyGreenstein(0.9))  # c = 0.4614 /mm


def test_diffusion_attenuation_by_hand() -> None:
    expected = math.sqrt(3 * 0.0003 * (0.0003 + 0.4611 * (1 - 0.9)))
    assert diffusion_attenuation(DENSE) == pytest.approx(expected, rel=1e-14)
    assert diffusion_attenuation(Medium(0.01, 0.2, Isotropic())) == pytest.approx(
        math.sqrt(3 * 0.01 * 0.21), rel=1e-14
    )
    assert diffusion_attenuation(Medium(0.0, 0.5)) == 0.0


def test_beer_lambert_by_hand() -> None:
    S = np.array([0.0, 1.0, 10.0, 184.0])
    expected = [1.0, math.exp(-0.4614), math.exp(-4.614), math.exp(-0.4614 * 184)]
    np.testing.assert_allclose(beer_lambert(S, DENSE), expected, rtol=1e-13)


def test_effective_attenuation_by_hand() -> None:
    S = np.array([0.0, 10.0, 100.0])
    expected = [1.0, math.exp(-0.45 * 4.614), math.exp(-0.45 * 46.14)]
    np.testing.assert_allclose(effective_attenuation(S, DENSE, 0.45), expected, rtol=1e-13)
    np.testing.assert_allclose(effective_attenuation(S, DENSE, 1.0), beer_lambert(S, DENSE), rtol=0)


def test_underflow_is_silent_zero() -> None:
    m = Medium(1e6, 1e6)
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        assert beer_lambert(1e7, m) == 0.0
