"""The pieces of the default's delta-Eddington split on their own: the forward part and what the
discrete-ordinates solver is given, and the collimated angular table."""

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render import renderer as renderer_module
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import Camera, PointLight, RenderScene
from mspsf.render.tables import model_tables
from mspsf.scene import HenyeyGreenstein, Medium

A, B, G = 0.001, 0.01, 0.8
BOX = 100.0


def _scene() -> RenderScene:
    cam = Camera((50, -100, 50), (50, 50, 50), fov=2.0, width=3, height=3)
    return RenderScene(Medium(A, B, HenyeyGreenstein(G)), (0, 0, 0), (BOX, BOX, BOX),
                       lights=(PointLight((50, 50, 80), 1.0),), camera=cam)  # fmt: skip


@pytest.mark.parametrize("order", [2, None])
def test_ordinates_forward_part_and_source_follow_the_split(order, monkeypatch):
    """With the diffuse light (the default) the forward part is the delta's,
    ``E V (e^{-c* col} - e^{-c col})`` with ``c* = a + b (1 - f)``, ``f = g^m``, and the ordinates get the
    source ``b (1 - f) rho E V e^{-c* col}``, the lobe ``(g - f) / (1 - f)`` about the light's direction
    of travel and the extinction ``c* rho``: at order 2 (delta-Eddington) and at the order the renderer
    chooses for g 0.8 at the default 128 directions (8)."""
    r = Renderer(_scene(), RenderSettings(resolution=8, spp=1, diffuse_resolution=8, split_order=order))
    assert r.split_order == (order or 8)
    f = G**r.split_order
    data = r.prepare_light(0)
    cols = r.k.columns(r.scene.lights[0], r.grid)
    reduced = A + B * (1 - f)
    lit = cols["irradiance"] * cols["visibility"]
    forward = lit * (np.exp(-reduced * cols["column"]) - np.exp(-(A + B) * cols["column"]))
    np.testing.assert_allclose(data.scattered_volume, forward, rtol=1e-5, atol=1e-7 * forward.max())
    captured = {}
    real = renderer_module.solve_ordinates

    def spy(q, dirs, scattering, extinction, g, h, n, medium):
        captured.update(q=q, dirs=dirs, scattering=scattering, extinction=extinction, g=g, n=n)
        return real(q, dirs, scattering, extinction, g, h, n, medium)

    monkeypatch.setattr(renderer_module, "solve_ordinates", spy)
    r._diffuse(r.scene.lights[0])
    cols = r.k.columns(r.scene.lights[0], r.diffuse_grid)
    rho = cols["density"]
    beam = cols["irradiance"] * cols["visibility"] * np.exp(-reduced * cols["column"])
    np.testing.assert_allclose(captured["q"], B * (1 - f) * rho * beam, rtol=1e-6)
    np.testing.assert_allclose(captured["scattering"], B * (1 - f) * rho, rtol=1e-6)
    np.testing.assert_allclose(captured["extinction"], reduced * rho, rtol=1e-6)
    assert captured["g"] == pytest.approx((G - f) / (1 - f)) and captured["n"] == 128
    away = r.diffuse_grid.centres() - np.reshape(r.scene.lights[0].position, (3, 1, 1, 1))
    np.testing.assert_allclose(captured["dirs"], away / np.linalg.norm(away, axis=0), rtol=1e-9)


def test_collimated_table_is_the_hg_phase_in_every_row():
    """The forward part keeps the light's direction: every row of the angular table is HG(theta), the
    one event at the sample; it integrates to 1 over the sphere."""
    medium = Medium(0.001, 0.01, HenyeyGreenstein(0.8))
    tables = model_tables(medium, corner=True, angular="collimated")
    theta = np.pi * tables.u_theta**2
    hg = (1 - 0.64) / (4 * np.pi * (1.64 - 1.6 * np.cos(theta)) ** 1.5)
    np.testing.assert_allclose(tables.ms_phase, np.broadcast_to(hg, tables.ms_phase.shape), rtol=1e-12)
    x = np.linspace(0.0, np.pi, 200001)
    row = medium.phase.pdf(np.cos(x))  # what the table is filled from, on a fine grid
    assert 2 * np.pi * np.trapezoid(row * np.sin(x), x) == pytest.approx(1.0, rel=1e-4)
    with pytest.raises(ValueError, match="corner"):
        model_tables(medium, corner=False, angular="collimated")
