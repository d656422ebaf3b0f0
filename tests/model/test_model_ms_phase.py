"""The Tessendorf-Wasson multiple-scattering phase function (the paper's section 4.5) against quadrature."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _model_reference import hg_pdf, ms_norm_reference, sphere_integral

from mspsf.model import ms_phase, ms_phase_norm, ms_scattering_order
from mspsf.scene import HenyeyGreenstein, Isotropic

HG09 = HenyeyGreenstein(0.9)

# N(ell) for HG g = 0.9 to 5 digits. The paper prints no values: these come from an independent
# quadrature (_model_reference.ms_norm_reference, in the variable theta / sqrt(n)), recomputed in
# test_table_is_the_reference_quadrature; docs/model.md has the definition.
QUADRATURE_TABLE = [
    ("0.01", "1.0047"),
    ("0.1", "1.0478"),
    ("0.5", "1.2529"),
    ("1", "1.5390"),
    ("2", "2.1946"),
    ("5", "4.4848"),
    ("10", "8.2637"),
    ("20", "14.903"),
    ("50", "30.585"),
    ("100", "49.471"),
]


@pytest.mark.parametrize(("ell", "printed"), QUADRATURE_TABLE)
def test_norm_matches_quadrature_table(ell: str, printed: str) -> None:
    decimals = len(printed.split(".")[1])
    value = float(ms_phase_norm(float(ell), HG09))
    assert abs(value - float(printed)) <= 0.5 * 10.0**-decimals  # agrees to every printed digit


@pytest.mark.parametrize(("ell", "printed"), QUADRATURE_TABLE)
def test_table_is_the_reference_quadrature(ell: str, printed: str) -> None:
    decimals = len(printed.split(".")[1])
    assert abs(ms_norm_reference(float(ell), 0.9) - float(printed)) <= 0.5 * 10.0**-decimals


def test_norm_table_vectorised() -> None:
    ell = np.array([float(e) for e, _ in QUADRATURE_TABLE])
    printed = np.array([float(p) for _, p in QUADRATURE_TABLE])
    np.testing.assert_allclose(ms_phase_norm(ell, HG09), printed, rtol=2e-5)


@pytest.mark.parametrize("g", [-0.99, -0.5, 0.3, 0.9, 0.999])
def test_norm_against_independent_quadrature(g: float) -> None:
    ell = np.logspace(-4, 4, 9)
    expected = np.array([ms_norm_reference(e, g) for e in ell])
    np.testing.assert_allclose(ms_phase_norm(ell, HenyeyGreenstein(g)), expected, rtol=1e-9)


@pytest.mark.parametrize(("ell", "g"), [(1e-3, 0.9), (0.7, 0.9), (30.0, 0.9), (5.0, 0.999), (2.0, -0.9)])
def test_integrates_to_one_over_the_sphere(ell: float, g: float) -> None:
    phase = HenyeyGreenstein(g)
    stretch = math.sqrt(ell / -math.expm1(-ell))
    total = sphere_integral(lambda t: float(ms_phase(ell, t, phase)), g, stretch)
    assert total == pytest.approx(1.0, rel=1e-9)


def test_tends_to_phase_function_as_ell_to_0() -> None:
    theta = np.linspace(0.0, math.pi, 37)
    pdf = np.array([hg_pdf(math.cos(t), 0.9) for t in theta])
    errors = [np.max(np.abs(ms_phase(ell, theta, HG09) / pdf - 1)) for ell in 10.0 ** -np.arange(2, 10)]
    assert np.all(np.diff(errors) < 0)
    assert errors[-1] < 1e-6
    np.testing.assert_allclose(ms_phase(0.0, theta, HG09), pdf, rtol=1e-12)


def test_norm_is_one_at_zero_and_for_isotropic() -> None:
    assert ms_phase_norm(0.0, HG09) == pytest.approx(1.0, rel=1e-13)
    ell = np.array([0.0, 0.1, 10.0, 1e4])
    np.testing.assert_allclose(ms_phase_norm(ell, Isotropic()), 1.0, rtol=1e-14)
    np.testing.assert_allclose(ms_phase(ell, 1.0, Isotropic()), 1 / (4 * math.pi), rtol=1e-14)


def test_broadcasting() -> None:
    ell = np.array([0.0, 0.5, 50.0])[:, None]
    theta = np.array([0.0, 0.3, 2.0, math.pi])
    out = ms_phase(ell, theta, HG09)
    assert out.shape == (3, 4) and out.dtype == np.float64
    for i in range(3):
        for j in range(4):
            assert out[i, j] == pytest.approx(float(ms_phase(ell[i, 0], theta[j], HG09)), rel=1e-14)
    # definition: P(theta / sqrt(n)) / N
    n = 50.0 / (1 - math.exp(-50.0))
    expected = hg_pdf(math.cos(2.0 / math.sqrt(n)), 0.9) / ms_norm_reference(50.0, 0.9)
    assert out[2, 2] == pytest.approx(expected, rel=1e-9)


def test_many_ell_at_once() -> None:
    ell = np.logspace(-4, 4, 20000)  # more than one internal chunk
    out = ms_phase_norm(ell, HG09)
    assert out.shape == ell.shape
    for i in (0, 4095, 4096, 12345, 19999):
        assert out[i] == pytest.approx(ms_norm_reference(float(ell[i]), 0.9), rel=1e-9)


def test_scattering_order() -> None:
    small = 1e-10
    assert ms_scattering_order(small) == pytest.approx(1 + small / 2, rel=1e-15)  # ell / (1 - e^-ell)
    assert ms_scattering_order(0.0) == 1.0
    assert ms_scattering_order(1.0) == pytest.approx(1 / (1 - math.exp(-1)), rel=1e-15)
    assert ms_scattering_order(1e4) == pytest.approx(1e4, rel=1e-15)
