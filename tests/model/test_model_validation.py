"""Bad input raises ValueError naming the parameter and the valid range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mspsf import model
from mspsf.scene import HenyeyGreenstein, Medium

M = Medium(0.001, 0.5, HenyeyGreenstein(0.9))


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, [1.0, -2.0], [0.0, math.nan], "ten"])
@pytest.mark.parametrize(
    "call",
    [
        lambda S: model.spread_variance(S, M),
        lambda S: model.spread_variance(S, M, form="tanh"),
        lambda S: model.spread_fwhm(S, M),
        lambda S: model.paper_short_limit(S, M),
        lambda S: model.tessendorf_long_limit(S, M),
        lambda S: model.beer_lambert(S, M),
        lambda S: model.effective_attenuation(S, M, 0.45),
        lambda S: model.spread_variance_coefficients(S, 0.1, 0.1, 0.1),
    ],
)
def test_bad_path_length(call, bad) -> None:
    with pytest.raises(ValueError, match=r"^S = .*valid range: finite and >= 0 mm"):
        call(bad)


@pytest.mark.parametrize("name", ["absorption", "scattering", "theta2"])
def test_bad_coefficient(name: str) -> None:
    args = {"absorption": 0.1, "scattering": 0.1, "theta2": 0.1}
    args[name] = np.array([0.1, -1e-3])
    with pytest.raises(ValueError, match=rf"^{name} = -0.001 .*negative; valid range"):
        model.spread_variance_coefficients(1.0, **args)
    with pytest.raises(ValueError, match=rf"^{name} = "):
        model.spread_variance_optical_coefficients(1.0, **args)


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_bad_correction(bad: float) -> None:
    for call in (model.spread_variance, model.spread_variance_optical, model.spread_fwhm):
        with pytest.raises(ValueError, match=r"^correction = .*valid range: finite and > 0"):
            call(1.0, M, correction=bad)


def test_bad_form() -> None:
    with pytest.raises(ValueError, match=r"^form = 'exact' is not valid; valid values: 'paper', 'tanh'"):
        model.spread_variance(1.0, M, form="exact")
    with pytest.raises(ValueError, match=r"^form = "):
        model.spread_fwhm(1.0, M, form="Paper")


def test_bad_shift_factor_ell_theta() -> None:
    with pytest.raises(ValueError, match=r"^shift = "):
        model.spread_fwhm(1.0, M, shift=-8.0)
    with pytest.raises(ValueError, match=r"^factor = "):
        model.effective_attenuation(1.0, M, -0.45)
    with pytest.raises(ValueError, match=r"^ell = .*valid range"):
        model.spread_variance_optical(-1.0, M)
    with pytest.raises(ValueError, match=r"^ell = .*valid range"):
        model.ms_phase_norm([1.0, math.nan], M.phase)
    with pytest.raises(ValueError, match=r"^theta = .*0 <= theta <= pi"):
        model.ms_phase(1.0, 3.5, M.phase)
    with pytest.raises(ValueError, match=r"^theta = .*valid range"):
        model.ms_phase(1.0, -0.1, M.phase)


def test_bad_medium_and_phase() -> None:
    with pytest.raises(ValueError, match=r"^medium = "):
        model.spread_variance(1.0, HenyeyGreenstein(0.9))
    with pytest.raises(ValueError, match=r"^medium = "):
        model.diffusion_attenuation(None)
    with pytest.raises(ValueError, match=r"^phase = "):
        model.mean_square_angle(M)
    with pytest.raises(ValueError, match=r"^phase = "):
        model.ms_phase_norm(1.0, "hg")
