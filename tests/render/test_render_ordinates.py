"""The discrete-ordinates solver of the diffuse light (:mod:`mspsf.render.ordinates`) against closed forms.

- One sweep: a uniform source in a homogeneous medium: ``L = (S / c) (1 - e^{-c s})`` with ``s`` the
  path back to the face the direction enters by, exact (to rounding) at every voxel none of whose
  interpolations reads a cell next to a side face, for an axis direction and for oblique ones: this
  checks the geometry, the half first step and the step's attenuation.
- Energy: a uniform source, emitted along an HG lobe, deep in a homogeneous medium of albedo 0.8: the
  fluence there is ``Q / a`` whatever the phase function, within 0.3 % at 16 and 48 directions (the bare
  quadrature of the phase matrix, not normalised, gives 1.26x at 16; without the geometric tail it is
  0.6 % low). The phase matrix's sums and mean cosine; a beam emits along its direction of travel.
- A uniform source in a thin sphere of radius ``R`` without extinction: the fluence at the centre is
  ``q R`` (the same closed form as the first flight's test).
- The camera's radiance of an HG-lobed field with a split HG phase: the HG lobes' Legendre moments
  multiply, so a lobe of mean cosine ``g1`` scattered by the phase ``f delta + (1 - f) HG_{g2}`` is
  ``f HG_{g1} + (1 - f) sum_l (2 l + 1) (g1 g2)^l P_l(mu) / (4 pi)``.
- The emission lobe (its mean cosine, its direction, its fluence) and the renderer's camera leg (the
  split phase of the medium's g: f = g^2, g' = g / (1 + g)) against closed forms.
- An occluder's face is like the grid's face: the medium beyond a black block is solved exactly as a
  grid that starts there.
- The delta-Eddington split keeps the mean cosine; bad input is refused with the name of what is wrong.
"""

import numpy as np
import pytest
from numpy.polynomial import legendre

import mspsf.render.renderer as renderer_module
from mspsf.render.ordinates import (
    MAX_ORDER,
    REST_MAX,
    THIN_EVENTS,
    OrdinatesField,
    Sweeps,
    camera_radiance,
    directions,
    ordinate_count,
    phase_matrix,
    solve_ordinates,
    split_order,
    split_phase,
)  # fmt: skip
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scenes import build_scene, homogeneous_cube, thin_box


def _hg(g, mu):
    return (1 - g * g) / (4 * np.pi * (1 + g * g - 2 * g * mu) ** 1.5)


@pytest.mark.parametrize("w", [(0.0, 0.0, 1.0), (0.3, -0.2, 0.93), (-0.8, 0.35, -0.45)])
def test_sweep_of_a_uniform_source_is_exact_where_the_side_faces_are_out_of_reach(w):
    n, h, c, s = 32, 2.0, 0.15, 3.0
    w = np.array(w) / np.linalg.norm(w)
    out = Sweeps(np.full((n, n, n), c), w[None], h)(np.full((1, n, n, n), s))[0]
    a = int(np.argmax(np.abs(w)))
    index = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"))
    steps = index[a] if w[a] > 0 else n - 1 - index[a]  # planes swept since the entry face
    back = (steps + 0.5) * h / abs(w[a])  # the path back to the entry face (mm)
    clear = np.ones(out.shape, bool)
    for i in (i for i in range(3) if i != a):  # every cell the interpolations read is inside the grid
        foot = index[i] - steps * w[i] / abs(w[a])
        clear &= (foot - steps >= 0) & (foot + steps <= n - 1)
    assert clear.sum() > 500
    exact = s / c * -np.expm1(-c * back)
    np.testing.assert_allclose(out[clear], exact[clear], rtol=1e-9)
    assert np.all(out <= s / c * -np.expm1(-c * back) + 1e-12)  # what left by a side face is missing


@pytest.mark.parametrize("directions", [16, 48])
def test_scattering_keeps_energy_deep_in_a_homogeneous_medium(directions):
    n, h, c, albedo = 16, 1.0, 3.0, 0.8
    shape = (n, n, n)
    light = np.zeros((3, *shape))
    light[2] = -1.0
    field = solve_ordinates(
        np.ones(shape), light, np.full(shape, albedo * c), np.full(shape, c), 0.5, h, n=directions
    )  # fmt: skip
    centre = field.fluence[6:10, 6:10, 6:10].mean()
    assert centre == pytest.approx(1.0 / ((1 - albedo) * c), rel=0.003)
    assert field.generations > 10


@pytest.mark.parametrize("n", [32, 64, 128])
def test_phase_matrix_keeps_energy_and_the_mean_cosine(n):
    """Rows and columns sum to 1, and the light scattered out of each direction has the mean cosine
    ``g`` of its lobe within 4 % (the quadrature's; at 16 directions it is 0.459 against 0.44)."""
    g, dirs = 0.44, directions(n)
    phase = phase_matrix(dirs, g)
    np.testing.assert_allclose(phase.sum(axis=0), 1.0, atol=1e-12)
    np.testing.assert_allclose(phase.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.sum(phase * (dirs @ dirs.T), axis=0), g, rtol=0.04)


@pytest.mark.parametrize("w", [(0.0, 0.0, 1.0), (0.3, -0.5, 0.81), (-0.9, 0.2, 0.1)])
@pytest.mark.parametrize("g", [0.2, 0.44])
def test_the_emission_lobe_has_the_beam_direction_and_mean_cosine(w, g):
    """A uniform source in a purely absorbing homogeneous medium (``c h = 1``): deep inside, each
    direction's radiance is the source's lobe over ``c`` (the sweep is exact for a uniform source), so the
    radiance's mean cosine about the light's direction of travel is the lobe's ``g``, its first moment
    points along that direction, and the fluence is ``q / c``. Measured at 64 directions: mean cosine
    within 0.5 % of ``g``, direction within 0.6 degrees, fluence within 0.05 % (the faces 7 voxels away);
    bounds 2 %, 2 degrees, 0.2 %. Catches a lobe at ``0.75 g`` (25 % low) or one toward the light."""
    shape, c = (14, 14, 14), 1.0
    w = np.array(w) / np.linalg.norm(w)
    light = np.broadcast_to(w[:, None, None, None], (3, *shape)).copy()
    zero = np.zeros(shape)
    field = solve_ordinates(np.ones(shape), light, zero, np.full(shape, c), g, 1.0, n=64)
    radiance = field.radiance[:, 7, 7, 7]
    moment = radiance @ field.dirs / radiance.sum()
    assert moment @ w == pytest.approx(g, rel=0.02)
    assert np.degrees(np.arccos(min(1.0, moment @ w / np.linalg.norm(moment)))) < 2.0
    assert field.fluence[7, 7, 7] == pytest.approx(1.0 / c, rel=0.002)


def test_the_beam_emits_along_its_direction():
    """One source voxel whose light travels along +x, no medium: the fluence 3 voxels downstream over the
    fluence 3 voxels upstream is the HG lobe's forward/backward ratio ``((1 + g) / (1 - g))^3`` (18.3 for
    g = 0.45) lowered by the sweep's numerical diffusion (the bilinear reads spread a point source's
    light sideways, which fills the backward side more than the forward): measured 0.78 (64 directions),
    0.80 (128), 0.80 (256) of it; bounds 0.7-1.0. A lobe at ``0.75 g`` gives 7.2 (0.39)."""
    g = 0.45
    shape = (15, 15, 15)
    q = np.zeros(shape)
    q[7, 7, 7] = 1.0
    light = np.zeros((3, *shape))
    light[0] = 1.0
    zero = np.zeros(shape)
    phi = solve_ordinates(q, light, zero, zero, g, 1.0, n=128).fluence
    assert 0.7 < phi[10, 7, 7] / phi[4, 7, 7] / ((1 + g) / (1 - g)) ** 3 < 1.0
    assert phi[7, 10, 7] == pytest.approx(phi[7, 4, 7], rel=0.1)  # sideways it is symmetric


def test_an_occluder_face_is_like_the_grid_face():
    """A black occluder filling the first 4 x-planes leaves the medium beyond it exactly as a grid that
    starts there: nothing comes out of either, and the radiance inside the occluder is zero."""
    shape, cut = (16, 12, 10), 4
    light = np.zeros((3, *shape))
    light[0] = 1.0
    medium = np.ones(shape, bool)
    medium[:cut] = False
    args = (np.ones(shape), light, np.full(shape, 0.15), np.full(shape, 0.2), 0.45, 1.0, 32)
    occluded = solve_ordinates(*args, medium=medium)
    trimmed = solve_ordinates(*(a[..., cut:, :, :] if np.ndim(a) > 2 else a for a in args))
    np.testing.assert_allclose(occluded.radiance[:, cut:], trimmed.radiance, rtol=1e-9, atol=1e-12)
    assert np.all(occluded.radiance[:, :cut] == 0)


def test_thin_sphere_fluence_at_the_centre():
    n, h, radius = 24, 10.0, 100.0
    centres = (np.arange(n) + 0.5) * h - n * h / 2
    x, y, z = np.meshgrid(centres, centres, centres, indexing="ij")
    inside = np.sqrt(x * x + y * y + z * z) < radius
    light = np.stack([np.ones(x.shape), np.zeros(x.shape), np.zeros(x.shape)])
    zero = np.zeros(x.shape)
    field = solve_ordinates(np.where(inside, 1.0, 0.0), light, zero, zero, 0.0, h, n=128)
    core = slice(n // 2 - 1, n // 2 + 1)
    assert field.fluence[core, core, core].mean() == pytest.approx(radius, rel=0.05)
    assert field.generations == 1


@pytest.mark.parametrize("f", [0.0, 0.5])
def test_camera_radiance_of_an_hg_lobe_multiplies_the_moments(f):
    g1, g2, n = 0.4, 0.45, 96
    dirs = directions(n)
    axis = np.array([0.0, 0.6, 0.8])
    lobe = _hg(g1, dirs @ axis)
    field = OrdinatesField(lobe[:, None, None, None] * np.ones((n, 1, 1, 3)), dirs, 1, 0.0)
    angles = np.array([0.0, 0.6, 1.4, 2.5])
    toward = np.stack([np.zeros(3), np.sin(angles[:3]), np.cos(angles[:3])])  # three voxels
    got = camera_radiance(field, toward[:, None, None, :], f, g2)[0, 0]
    mu = np.cos(angles[:3] - np.arctan2(0.6, 0.8))
    series = legendre.legval(mu, [(2 * k + 1) * (g1 * g2) ** k / (4 * np.pi) for k in range(60)])
    exact = f * _hg(g1, mu) + (1 - f) * series
    # the delta's L(w_c) is interpolated with a kernel of half the directions' spacing, which rounds the
    # lobe's peak off by 4-6 % (measured); the lobe's own part is a quadrature, within 2 %
    np.testing.assert_allclose(got, exact, rtol=0.07 if f else 0.02)


@pytest.mark.parametrize("order", [2, 8])
@pytest.mark.parametrize("axis", [(0.0, 1.0, 0.0), (1.0, 1.0, 0.0)])
def test_the_renderer_scores_the_camera_leg_with_the_split_phase(axis, order, monkeypatch):
    """The renderer's camera leg, closed form: with the solve replaced by a known field (an HG lobe of mean
    cosine ``g1 = 0.5`` about ``axis`` at every voxel), the field :class:`Renderer` marches is the lobe
    scattered toward the camera by the split of the medium's ``g = 0.8``: ``f = g^m``,
    ``g' = (g - f) / (1 - f)`` (order ``m = 2``, delta-Eddington: Joseph et al. 1976, and the order the
    renderer chooses for g 0.8 at 128 directions, 8),
    ``f HG_{g1}(mu) + (1 - f) sum_l (2 l + 1) (g1 g')^l P_l(mu) / (4 pi)``, ``mu`` the cosine between
    ``axis`` and the voxel's direction to the camera (-1 to -0.5 here, where the delta's interpolation is
    smooth). Measured within 1.6 % (order 2) and 1.3 % (order 8) at 96
    directions; bound 3 %. Scored with the full ``g`` instead of ``g'`` it is 17-23 % off (order 2),
    without the delta's share 48-58 %."""
    g, g1, n = 0.8, 0.5, 96
    axis = np.array(axis) / np.linalg.norm(axis)

    def known_field(source, *_args):
        dirs = directions(n)
        return OrdinatesField(_hg(g1, dirs @ axis)[:, None, None, None] * np.ones((1, *source.shape)), dirs,
                              1, 0.0)  # fmt: skip

    monkeypatch.setattr(renderer_module, "solve_ordinates", known_field)
    scene = homogeneous_cube(2.25, g, 4)
    settings = RenderSettings(resolution=8, diffuse_resolution=8, directions=n, split_order=order)
    renderer = Renderer(scene, settings)
    assert renderer.split_order == order
    got = renderer._diffuse(scene.lights[0])
    toward = np.asarray(scene.camera.origin)[:, None, None, None] - renderer.diffuse_grid.centres()
    mu = np.einsum("c,c...->...", axis, toward / np.linalg.norm(toward, axis=0))
    f = g**renderer.split_order
    g_rest = (g - f) / (1 - f)
    series = legendre.legval(mu, [(2 * k + 1) * (g1 * g_rest) ** k / (4 * np.pi) for k in range(60)])
    np.testing.assert_allclose(got, f * _hg(g1, mu) + (1 - f) * series, rtol=0.03)


def test_the_split_keeps_the_mean_cosine():
    for g in (0.0, 0.5, 0.85):
        f, rest = split_phase(g)
        assert f + (1 - f) * rest == pytest.approx(g)
        assert f == pytest.approx(g * g) and rest == pytest.approx(g / (1 + g))  # delta-Eddington
        for order in (3, 6, 8):
            f, rest = split_phase(g, order)
            assert f == pytest.approx(g**order) and f + (1 - f) * rest == pytest.approx(g)
    with pytest.raises(ValueError, match="split order"):
        split_phase(0.8, 1)


@pytest.mark.parametrize(
    "g, n, order",
    [(0.0, 128, 8), (0.6, 128, 8), (0.7, 128, 8), (0.8, 128, 8), (0.85, 128, 6), (0.9, 128, 5),
     (0.99, 128, 4), (0.8, 256, 8), (0.8, 64, 4), (0.85, 100, 4), (0.9, 64, 3), (0.9, 16, 3)],
)  # fmt: skip
def test_the_split_order_is_the_highest_whose_rest_the_directions_carry(g, n, order):
    """The chosen order's rest has a mean cosine at most REST_MAX of the directions (128 and more: 0.76,
    fewer: 0.70) and the next order's (below MAX_ORDER) more (order 2's rest, ``g / (1 + g)``, is never
    above 0.5)."""
    cap = REST_MAX[128] if n >= 128 else REST_MAX[64]
    assert split_order(g, n) == order
    assert split_phase(g, order)[1] <= cap
    if order < MAX_ORDER:
        assert split_phase(g, order + 1)[1] > cap


@pytest.mark.parametrize("g", [0.6, 0.8, 0.9])
def test_a_thin_medium_takes_delta_eddington_at_64_directions(g):
    """Below THIN_EVENTS (a scattering optical depth of 1 across the box) the split is delta-Eddington and
    the directions 64, whatever ``g`` and the directions set; at and above it the cap's order and 128."""
    assert ordinate_count(0.5) == 64 and ordinate_count(THIN_EVENTS) == ordinate_count(20.0) == 128
    for n in (64, 128, 256):
        assert split_order(g, n, events=0.999 * THIN_EVENTS) == 2
        assert split_order(g, n, events=THIN_EVENTS) == split_order(g, n) > 2


@pytest.mark.parametrize(
    "scene, dirs, order",
    [(build_scene("room", 4, 4, 8), 64, 2), (thin_box(4), 64, 2), (build_scene("spot", 4, 4, 8), 128, 8),
     (homogeneous_cube(2.25, 0.8, 4), 128, 8), (homogeneous_cube(5.0, 0.85, 4), 128, 6)],
)  # fmt: skip
def test_the_renderer_chooses_directions_and_order_from_the_box_and_reports_them(scene, dirs, order):
    """The room and the thin box (scattering optical depth 0.5 across the box) are thin; the spot (2.0)
    and the cubes (2.2, 5.0) are not. The choice is reported in the render's info."""
    renderer = Renderer(scene, RenderSettings(resolution=8, diffuse_resolution=4, spp=1, ms_skip=0.0))
    assert (renderer.directions, renderer.split_order) == (dirs, order)
    info = renderer.render().info
    assert (info["directions"], info["split_order"]) == (dirs, order)


def test_bad_input_is_refused():
    shape = (4, 4, 4)
    ones, light = np.ones(shape), np.zeros((3, *shape))
    light[0] = 1.0
    with pytest.raises(ValueError, match="directions"):
        directions(4)
    with pytest.raises(ValueError, match="scattering shape"):
        solve_ordinates(ones, light, np.ones((4, 4, 3)), ones, 0.5, 1.0)
    with pytest.raises(ValueError, match="light_dirs shape"):
        solve_ordinates(ones, light[:2], ones, ones, 0.5, 1.0)
    with pytest.raises(ValueError, match="g = "):
        solve_ordinates(ones, light, ones, ones, 1.0, 1.0)
