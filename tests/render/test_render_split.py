"""The pieces of the split and collimated readings on their own: the forward part and the diffuse source
of the first split, the HG closure of the diffuse field against the closed form on one ray, the
collimated angular table and what the first flight is given."""

import dataclasses
import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render import renderer as renderer_module
from mspsf.render.marching import MarchSteps, march_diffuse
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import Camera, PointLight, RenderScene
from mspsf.render.tables import model_tables
from mspsf.render.weights import MSWeight
from mspsf.scene import HenyeyGreenstein, Medium

A, B, G = 0.001, 0.01, 0.8
BOX = 100.0


def _scene() -> RenderScene:
    cam = Camera((50, -100, 50), (50, 50, 50), fov=2.0, width=3, height=3)
    return RenderScene(Medium(A, B, HenyeyGreenstein(G)), (0, 0, 0), (BOX, BOX, BOX),
                       lights=(PointLight((50, 50, 80), 1.0),), camera=cam)  # fmt: skip


def _hg(mean_cos: float, mu: float) -> float:
    return (1 - mean_cos**2) / (4 * math.pi * (1 + mean_cos**2 - 2 * mean_cos * mu) ** 1.5)


@pytest.mark.parametrize("closure", ["hg", "p1"])
@pytest.mark.parametrize("flux_y", [-0.5, 0.5])
def test_closure_matches_the_closed_form_on_the_axis(closure, flux_y):
    """Constant fluence 1 and flux (0, flux_y, 0) through a homogeneous box, seen along +y: the pixel is
    (b / c)(1 - e^{-c L}) times the in-scattered radiance, HG_{f g}(+-1) for the HG lobe (f = |F| / phi)
    and (1 + 3 g F . w) / (4 pi) for P1 (clipped at 0). A sign error or a lost g is off by 2x or more."""
    r = Renderer(_scene(), RenderSettings(resolution=8, spp=4, diffuse_resolution=8))
    grid = r.diffuse_grid
    flux = np.zeros((3, *grid.dims))
    flux[1] = flux_y
    image = march_diffuse(r.k, grid, np.ones(grid.dims), flux, MarchSteps(1.0, 1.0, 1.0, 4, 5), closure)
    mu = -np.sign(flux_y)  # F . w / |F| with w = -d toward the camera
    f = abs(flux_y)
    inscatter = _hg(G * f, mu) if closure == "hg" else max(1 + 3 * G * f * mu, 0.0) / (4 * math.pi)
    want = B / (A + B) * -math.expm1(-(A + B) * BOX) * inscatter
    assert image[1, 1] == pytest.approx(want, rel=5e-3)


def test_bad_closure_is_refused():
    r = Renderer(_scene(), RenderSettings(resolution=4, spp=1, diffuse_resolution=4))
    grid = r.diffuse_grid
    with pytest.raises(ValueError, match="closure"):
        march_diffuse(
            r.k, grid, np.ones(grid.dims), np.zeros((3, *grid.dims)), MarchSteps(1, 1, 1, 1, 0), "p2"
        )


def test_first_split_keeps_g_of_the_forward_part():
    settings = RenderSettings(resolution=8, spp=1, ms_weight=MSWeight.collimated())
    split = Renderer(_scene(), settings).prepare_light(0)
    whole = Renderer(
        _scene(), dataclasses.replace(settings, ms_weight=MSWeight.diffusive("eq17"))
    ).prepare_light(0)
    np.testing.assert_allclose(split.scattered_volume, G * whole.scattered_volume, rtol=1e-6)
    assert whole.scattered_volume.max() > 0


def test_first_split_diffuse_source_is_the_reduced_beam(monkeypatch):
    """With the split the diffuse source is b (1 - g) rho E V e^{-kappa col}; without it
    b (1 - g) rho E V b T(col), which is smaller (it lacks the first event's share)."""
    captured = []
    real = renderer_module.diffuse_field
    monkeypatch.setattr(
        renderer_module, "diffuse_field", lambda q, *a, **k: captured.append(q) or real(q, *a, **k)
    )
    for weight in (MSWeight(solver="diffusion"), MSWeight.diffusive("eq17")):
        r = Renderer(_scene(), RenderSettings(resolution=8, spp=1, diffuse_resolution=8, ms_weight=weight))
        r._diffuse(r.scene.lights[0])
    cols = r.k.columns(r.scene.lights[0], r.diffuse_grid)
    kappa = A + B * (1 - G)
    unit = B * (1 - G) * cols["density"] * cols["irradiance"] * cols["visibility"]
    np.testing.assert_allclose(captured[0], unit * np.exp(-kappa * cols["column"]), rtol=1e-6)
    assert np.all(captured[1] <= captured[0]) and captured[1].sum() < 0.9 * captured[0].sum()


def test_first_flight_takes_the_same_source(monkeypatch):
    """With ``first_flight`` the renderer hands the same diffuse source to the first-collision field."""
    captured = []
    real_plain, real_first = renderer_module.diffuse_field, renderer_module.first_collision_field
    monkeypatch.setattr(
        renderer_module, "diffuse_field", lambda q, *a: captured.append(q) or real_plain(q, *a)
    )
    first_args = []

    def first(q, *a):
        captured.append(q)
        first_args.append(a[:3])
        return real_first(q, *a)

    monkeypatch.setattr(renderer_module, "first_collision_field", first)
    for weight in (MSWeight(solver="diffusion"), MSWeight.collimated()):
        r = Renderer(_scene(), RenderSettings(resolution=8, spp=1, diffuse_resolution=8, ms_weight=weight))
        r._diffuse(r.scene.lights[0])
    np.testing.assert_allclose(captured[1], captured[0], rtol=1e-12)
    extinction, scattering, kappa = first_args[0]
    rho = r.k.columns(r.scene.lights[0], r.diffuse_grid)["density"]
    np.testing.assert_allclose(extinction, (A + B) * rho, rtol=1e-6)
    np.testing.assert_allclose(scattering, B * rho, rtol=1e-6)
    np.testing.assert_allclose(kappa, (A + B * (1 - G)) * rho, rtol=1e-6)


def test_ordinates_forward_part_and_source_follow_the_delta_eddington_split(monkeypatch):
    """With solver ``ordinates`` the forward part is the delta's, ``E V (e^{-c* col} - e^{-c col})`` with
    ``c* = a + b (1 - g^2)``, and the ordinates get the source ``b (1 - g^2) rho E V e^{-c* col}``, the
    lobe ``g / (1 + g)`` about the light's direction of travel and the extinction ``c* rho``."""
    r = Renderer(_scene(), RenderSettings(resolution=8, spp=1, diffuse_resolution=8))
    data = r.prepare_light(0)
    cols = r.k.columns(r.scene.lights[0], r.grid)
    reduced = A + B * (1 - G * G)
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
    np.testing.assert_allclose(captured["q"], B * (1 - G * G) * rho * beam, rtol=1e-6)
    np.testing.assert_allclose(captured["scattering"], B * (1 - G * G) * rho, rtol=1e-6)
    np.testing.assert_allclose(captured["extinction"], reduced * rho, rtol=1e-6)
    assert captured["g"] == pytest.approx(G / (1 + G)) and captured["n"] == 64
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
