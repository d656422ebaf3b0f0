"""The pieces of the default's delta-Eddington split on their own: the forward part and what the
discrete-ordinates solver is given, and the collimated angular table."""

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render import renderer as renderer_module
from mspsf.render.renderer import Renderer, RenderSettings, voxel_mean_density
from mspsf.render.scene import Camera, PointLight, RenderScene
from mspsf.render.scenes import build_scene
from mspsf.render.tables import model_tables
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium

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


def _checkerboard_scene() -> RenderScene:
    """A 100 x 100 x 200 mm box whose 4 x 4 x 8 density cells (25 mm) alternate 0 and 1."""
    i, j, k = np.indices((4, 4, 8))
    cam = Camera((50, -100, 100), (50, 50, 100), fov=2.0, width=3, height=3)
    return RenderScene(Medium(A, B, HenyeyGreenstein(G)), (0, 0, 0), (BOX, BOX, 2 * BOX),
                       density=DensityGrid((i + j + k) % 2), lights=(PointLight((50, 50, 230), 1.0),),
                       camera=cam)  # fmt: skip


def test_diffuse_grid_holds_each_voxels_mean_density(monkeypatch):
    """On a diffuse grid twice as coarse as the density (50 mm voxels on 25 mm cells) the solver gets
    each voxel's mean density, 0.5 of the checkerboard everywhere (scattering ``b (1 - f) 0.5``,
    extinction ``c* 0.5``). The voxel centres lie on cell boundaries: the old nearest sample there reads
    one cell of eight for the voxel, 0 or 1, and fails the same check."""
    r = Renderer(_checkerboard_scene(), RenderSettings(resolution=4, spp=1, diffuse_resolution=4))
    assert r.diffuse_grid.dims == (2, 2, 4)
    captured = {}
    real = renderer_module.solve_ordinates

    def spy(q, dirs, scattering, extinction, g, h, n, medium):
        captured.update(scattering=scattering, extinction=extinction)
        return real(q, dirs, scattering, extinction, g, h, n, medium)

    monkeypatch.setattr(renderer_module, "solve_ordinates", spy)
    r._diffuse(r.scene.lights[0])
    f = G**r.split_order
    np.testing.assert_allclose(captured["scattering"], np.full((2, 2, 4), 0.5 * B * (1 - f)), rtol=1e-12)
    np.testing.assert_allclose(
        captured["extinction"], np.full((2, 2, 4), 0.5 * (A + B * (1 - f))), rtol=1e-12
    )
    sampled = r.k.columns(r.scene.lights[0], r.diffuse_grid)["density"]
    assert set(np.unique(sampled)) <= {0.0, 1.0}  # the centre's sample: no voxel at 0.5


def _mass_and_centroid(values: np.ndarray, size: tuple[float, ...]) -> tuple[float, np.ndarray]:
    """The mass (density x mm^3) and centroid (mm) of cell-centred ``values`` over a box of ``size`` mm
    from the origin."""
    cells = [s / n for s, n in zip(size, values.shape, strict=True)]
    axes = np.meshgrid(
        *[(np.arange(n) + 0.5) * c for n, c in zip(values.shape, cells, strict=True)], indexing="ij"
    )
    return float(values.sum() * np.prod(cells)), np.array([np.sum(x * values) / values.sum() for x in axes])


def test_plume_diffuse_grid_keeps_the_density_mass_and_centroid():
    """The plume's default diffuse grid (16 x 16 x 32 voxels of 31.25 mm over its 32^3 density of
    15.6 x 15.6 x 31.25 mm cells) holds the density's mass within 0.1 % and its centroid within 0.5 mm.
    The nearest sample at the voxel centres, which the renderer used before, moves the centroid by
    10.9 mm (half a cell in x and in y: the plume's MS bias -10.4 % instead of -1.9 % at 64x64) and
    fails the same check."""
    scene = build_scene("plume", 16, 16, 32)
    r = Renderer(scene, RenderSettings())
    assert r.diffuse_grid.dims == (16, 16, 32)
    mass, centroid = _mass_and_centroid(scene.density_array(), scene.size)
    for coarse, right in ((voxel_mean_density(scene, r.diffuse_grid), True),
                          (r.k.columns(scene.lights[0], r.diffuse_grid)["density"], False)):  # fmt: skip
        m, c = _mass_and_centroid(coarse, scene.size)
        shift = float(np.linalg.norm(c - centroid))
        assert (abs(m / mass - 1) < 1e-3 and shift < 0.5) == right, (
            f"mass {m / mass:.4f}, moved {shift:.2f} mm"
        )
