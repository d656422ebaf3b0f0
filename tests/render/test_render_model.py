"""The renderer uses the model package's eq. 18 and P_MS (not copies): patch them and see it change."""

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf import model
from mspsf.render import tables
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import Camera, PointLight, RenderScene
from mspsf.render.weights import MSWeight
from mspsf.scene import HenyeyGreenstein, Medium

MEDIUM = Medium(0.001, 0.02, HenyeyGreenstein(0.9))


def _scene():
    return RenderScene(
        MEDIUM, (0, 0, 0), (100, 100, 100),
        lights=(PointLight((50, 60, 50), 1e3),),
        camera=Camera((50, -120, 50), (50, 50, 50), width=12, height=12),
    )  # fmt: skip


BOTH_LEGS = MSWeight.both_legs()


def _multiple(weight=BOTH_LEGS):
    """Algorithm 2 with a reading that looks up P_MS (the default's Poisson table is not the model's)."""
    return Renderer(_scene(), RenderSettings(resolution=16, spp=1, ms_weight=weight)).multiple(0)


def test_tables_hold_the_model_values():
    t = tables.model_tables(MEDIUM)
    ell = np.exp(t.log_ell)
    theta2 = model.mean_square_angle(MEDIUM.phase)
    w2 = model.spread_variance_optical_coefficients(ell, MEDIUM.absorption, MEDIUM.scattering, theta2)
    np.testing.assert_allclose(t.width_factor * ell, np.sqrt(w2), rtol=1e-12)
    theta = np.pi * t.u_theta**2
    np.testing.assert_allclose(
        t.ms_phase[::40], model.ms_phase(ell[::40, None], theta, MEDIUM.phase), rtol=1e-12
    )
    assert t.alpha == pytest.approx(1 / (2 * theta2))
    # the paper's eq. 18 (section 4.5): w_opt^2 = <theta^2> ell^3 / (24 (1 + <theta^2> (a/b) ell^2 / 12)),
    # physical w = w_opt / b
    b, S = MEDIUM.scattering, 40.0
    ell0 = b * S
    w_opt2 = theta2 * ell0**3 / (24 * (1 + theta2 * (MEDIUM.absorption / b) * ell0**2 / 12))
    assert t.width(np.array(ell0), np.array(S)) == pytest.approx(np.sqrt(w_opt2) / b, rel=1e-3)


def test_patching_eq18_changes_the_render(monkeypatch):
    base = _multiple()
    real = model.spread_variance_optical_coefficients
    monkeypatch.setattr(model, "spread_variance_optical_coefficients", lambda *a, **k: 100.0 * real(*a, **k))
    wide = _multiple()
    assert np.abs(wide - base).max() > 1e-3 * np.abs(base).max()


def test_patching_ms_phase_changes_the_render(monkeypatch):
    base = _multiple()
    real = model.ms_phase
    monkeypatch.setattr(model, "ms_phase", lambda *a, **k: 2.0 * real(*a, **k))
    np.testing.assert_allclose(_multiple(), 2.0 * base, rtol=1e-4, atol=1e-12)


def test_growing_step_is_a_consistent_quadrature():
    # the step grows with the projected blur width; the sum weights every sample by its step, so a
    # finer step scale changes the image by quadrature error only (a few % here), not by a factor
    means = []
    for scale in (0.25, 1.0):
        r = Renderer(_scene(), RenderSettings(resolution=16, spp=4, step_scale=scale))
        means.append(r.multiple(0).mean())
    assert means[1] == pytest.approx(means[0], rel=0.05)


def test_poisson_table_is_a_normalised_direction_distribution():
    """Independent checks of :func:`tables.poisson_phase`: it integrates to 1, its mean cosine is
    E[g^N | N >= 1] for N ~ Poisson(ell) (HG moments multiply), as ell -> 0 it is the HG phase
    function itself (closed form), and with the corner event one more factor g."""
    g = 0.85
    theta = np.linspace(0.0, np.pi, 40001)
    ell = np.array([1e-6, 0.5, 3.0, 30.0])
    for corner in (False, True):
        p = tables.poisson_phase(ell, theta, g, corner)
        norm = 2 * np.pi * np.trapezoid(p * np.sin(theta), theta, axis=1)
        np.testing.assert_allclose(norm, 1.0, atol=2e-6)
        mean_cos = 2 * np.pi * np.trapezoid(p * np.sin(theta) * np.cos(theta), theta, axis=1)
        want = (np.exp(-ell * (1 - g)) - np.exp(-ell)) / -np.expm1(-ell) * (g if corner else 1.0)
        np.testing.assert_allclose(mean_cos, want, atol=2e-5)
    hg = (1 - g * g) / (4 * np.pi * (1 + g * g - 2 * g * np.cos(theta[::400])) ** 1.5)
    np.testing.assert_allclose(tables.poisson_phase(ell[:1], theta[::400], g)[0], hg, rtol=1e-4)
