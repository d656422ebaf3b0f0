"""The forced-collision reference (:mod:`mspsf.render.collision_reference`) against closed forms and
volpath.

Its sampling parts against closed forms: the equiangular next-event weight integrates ``b exp(-c s) /
r^2`` along a segment (scipy's ``quad``), the truncated exponential has its mean, the phase sampling has
HG's first two moments (``g`` and ``(1 + 2 g^2) / 3``). Its images against volpath at 16x16 in two
homogeneous scenes where volpath resolves every order cheaply: ``thin_box`` (a point light outside a thin
box, optical depth 0.55 across) and the homogeneous cube of optical depth 2.25 (a sun; the directional
branch). The single scattering against ``max_depth = 2`` and the orders >= 2 against
:func:`mspsf.render.mitsuba_ref.multiple_reference`; both are unbiased for the same scene, so the bound
is ``|bias| <= 4 s``, s the two estimates' standard errors in quadrature; the closed-form tests allow 4
standard errors of their 200,000 samples too. Measured over five seed sets nobody chose
(``secrets.randbelow``, 2026-12-25, with the photon engine's HG sampler): the images' |bias| / s at most
2.03 (20 comparisons), the closed forms' |z| at most 1.67 (35). Mutations of the module, each in a
throwaway copy, each failing 1-4 of these tests: the next event's outgoing direction reversed (all four
image tests), the segment's scattering probability without ``1 - exp(-c L)`` (the truncated exponential's
test, three image tests), the equiangular weight without ``r^2`` (both next-event tests, the thin box's
images), the new direction drawn about ``-w`` (both moment tests, both multiple-scattering tests), no
transmittance to the light (all four image tests), the albedo dropped (the truncated exponential's test,
three image tests), HG sampled with ``-g`` (both moment tests, both multiple-scattering tests), no
transmittance along the segment to the next-event point (both next-event tests, the thin box's images);
and three in the haze's geometry (a camera inside the medium, a light inside the box, a table), each
caught by the geometry tests: the light's path taken inside the box to the box's far side instead of the
light, occluders ignored at the next event, camera rays stopped at the reference sphere. Unchanged, the
copy passes.
"""

import math

import numpy as np
import pytest
from scipy import integrate

import mspsf  # noqa: F401
from mspsf.render.collision_reference import _Tracer, forced_collision_orders
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import multiple_reference, reference
from mspsf.render.scene import Camera, Occluder, PointLight, RenderScene
from mspsf.render.scenes import build_scene, homogeneous_cube, thin_box
from mspsf.scene import HenyeyGreenstein, Medium

LANES = 200_000
SEEDS = {"forced": 1, "volpath": 5}
SCENES = {"thin box": lambda: thin_box(16), "cube tau 2.25": lambda: homogeneous_cube(2.25, 0.8, 16)}
RUNS = {"thin box": (4096, 12, 16384), "cube tau 2.25": (512, 30, 4096)}
"""Per scene: the forced-collision spp and orders (the last order below 1e-9 of the first), and the
volpath spp of the multiple-scattering reference (8 batches each; the single scattering's 4096)."""


def _lanes(tracer: _Tracer, seed: int = 3):
    """PCG32 lanes with random initial states (consecutive ones give a lattice, not independent samples)."""
    states = np.random.default_rng(seed).integers(0, 2**63, LANES, dtype=np.uint64)
    return tracer.m.PCG32(LANES, tracer.m.UInt64(states))


def _mean_and_error(values) -> tuple[float, float]:
    array = np.asarray(values, dtype=np.float64)
    return float(array.mean()), float(array.std(ddof=1) / math.sqrt(array.size))


SEGMENTS = [((100, 0, 95), (0, 1, 0), 400.0), ((0, 90, 0), (1, 1, 1), 150.0)]
"""(start mm, direction, length mm) of the next-event test: one passes 5 mm from its light."""


@pytest.mark.parametrize("start, direction, length", SEGMENTS)
def test_equiangular_next_event_integrates_the_inverse_square(start, direction, length):
    scene = thin_box(4)
    tracer = _Tracer(scene, None)
    light = PointLight((100.0, 120.0, 100.0), 7.0)
    m, dr = tracer.m, tracer.dr
    w = np.array(direction, float) / np.linalg.norm(direction)
    x = m.Array3f(*[float(v) + dr.zeros(m.Float, LANES) for v in start])
    s, weight = tracer.light_point(_lanes(tracer), light, x, tracer.k.vec(w), m.Float(length))
    r2 = dr.squared_norm(x + tracer.k.vec(w) * s - tracer.k.vec(light.position))
    estimate, error = _mean_and_error(weight * light.intensity / r2)

    def integrand(t: float) -> float:
        r2 = float(np.sum((np.add(start, t * w) - light.position) ** 2))
        return tracer.b * math.exp(-tracer.c * t) * light.intensity / r2

    closest = float(np.dot(np.subtract(light.position, start), w))
    exact = integrate.quad(integrand, 0.0, length, points=[closest])[0]
    assert abs(estimate - exact) <= 4 * error + 1e-5 * exact, (estimate, error, exact)


def test_truncated_exponential_has_its_mean_and_scattering_probability():
    tracer = _Tracer(homogeneous_cube(5.0, 0.85, 4), None)
    length, c = 150.0, tracer.c
    s, scatter = tracer.collide(_lanes(tracer), tracer.m.Float(length))
    mean, error = _mean_and_error(s)
    exact = 1.0 / c - length * math.exp(-c * length) / (1.0 - math.exp(-c * length))
    assert abs(mean - exact) <= 4 * error
    assert float(scatter[0]) == pytest.approx(tracer.b / c * -math.expm1(-c * length), rel=1e-5)


@pytest.mark.parametrize("name", ["haze", "spot"])
def test_phase_sampling_has_the_hg_moments(name):
    scene = build_scene(name, 4, 4, 4)
    tracer = _Tracer(scene, None)
    m, dr = tracer.m, tracer.dr
    w = dr.normalize(m.Array3f(0.3, -0.5, 0.8))
    cosines = dr.dot(tracer.scatter(_lanes(tracer), w + dr.zeros(m.Array3f, LANES)), w)
    g = scene.medium.phase.g  # the scene's, not the tracer's copy
    for power, exact in ((1, g), (2, (1 + 2 * g * g) / 3)):
        mean, error = _mean_and_error(np.asarray(cosines, np.float64) ** power)
        assert abs(mean - exact) <= 4 * error, (power, mean, error, exact)


@pytest.fixture(scope="module")
def images():
    out = {}
    for name, build in SCENES.items():
        scene = build()
        spp, orders, ms_spp = RUNS[name]
        forced = forced_collision_orders(scene, spp, 8, orders=orders, seed=SEEDS["forced"])
        single = reference(scene, 4096, 8, max_depth=2, seed=SEEDS["volpath"], cache=False)
        out[name] = forced, single, multiple_reference(scene, ms_spp, 8, seed=SEEDS["volpath"])
    return out


@pytest.mark.parametrize("name", list(SCENES))
@pytest.mark.parametrize("part", ["single", "multiple"])
def test_orders_agree_with_volpath(images, name, part):
    forced, single, multiple = images[name]
    if part == "single":
        mine, mine_err, theirs = forced.mean[0], forced.stderr[0], single
    else:
        ms = forced.summed(2)
        mine, mine_err, theirs = ms.mean, ms.stderr, multiple
    m = image_metrics(mine, theirs.mean, np.hypot(mine_err, theirs.stderr))
    assert m["rel_bias_err"] < 0.015  # both resolve the part to 1.5 %
    assert abs(m["rel_bias"]) <= 4 * m["rel_bias_err"], (m["rel_bias"], m["rel_bias_err"])


def _box_with_a_table(light) -> RenderScene:
    """A 200 mm box (optical depth 2.2 across) with a light, a table at z 60-70 under its centre and a
    camera inside the medium: the haze's geometry, denser."""
    return RenderScene(
        Medium(0.001, 0.01, HenyeyGreenstein(0.9)), (0.0, 0.0, 0.0), (200.0, 200.0, 200.0),
        lights=(light,), camera=Camera((100.0, 10.0, 100.0), (100.0, 100.0, 150.0), width=4, height=4),
        occluders=(Occluder((80.0, 80.0, 60.0), (120.0, 120.0, 70.0)),),
    )  # fmt: skip


@pytest.mark.parametrize("height", [150.0, 260.0])  # inside the box, 60 mm above it
def test_light_arrives_through_the_box_only_and_not_through_the_table(height):
    light = PointLight((100.0, 100.0, height), 5.0)
    tracer = _Tracer(_box_with_a_table(light), None)
    points = np.array([[100.0, 100.0, 20.0], [30.0, 100.0, 20.0], [100.0, 190.0, 190.0]])
    y = tracer.m.Array3f(*[tracer.m.Float(points[:, i]) for i in range(3)])
    _, arrives = tracer.arriving(light, y)
    distance = np.linalg.norm(points - light.position, axis=1)
    in_box = distance * (1.0 if height < 200 else (200.0 - points[:, 2]) / (height - points[:, 2]))
    exact = light.intensity / distance**2 * np.exp(-tracer.c * in_box) * np.array([0.0, 1.0, 1.0])
    assert np.allclose(np.asarray(arrives), exact, rtol=1e-5, atol=0.0)


def test_camera_segments_start_at_the_camera_and_stop_at_the_table():
    scene = _box_with_a_table(PointLight((100.0, 100.0, 150.0), 5.0, reference_radius=15.0))
    tracer = _Tracer(scene, None)
    x, w, length, _ = tracer.camera_segments(1, seed=0)
    x, w, length = np.asarray(x).T, np.asarray(w).T, np.asarray(length)
    assert np.allclose(x, scene.camera.origin)  # the camera is inside the medium
    end = x + w * length[:, None]
    on_wall = np.isclose(end, 0.0, atol=1e-3) | np.isclose(end, 200.0, atol=1e-3)
    on_table = np.all(
        (end >= np.array([80, 80, 60]) - 1e-3) & (end <= np.array([120, 120, 70]) + 1e-3), axis=1
    )
    assert np.all(on_wall.any(axis=1) | on_table)
    ray = tracer.m.Array3f(100.0, 100.0, 150.0), tracer.m.Array3f(0.0, 0.0, -1.0)
    assert float(tracer.segment_length(*ray)[0]) == pytest.approx(
        80.0, rel=1e-5
    )  # the light's sphere is no wall


def test_rejects_a_density_grid_and_bad_counts():
    with pytest.raises(ValueError, match="homogeneous"):
        forced_collision_orders(build_scene("cloud", 4, 4, 4), 4)
    with pytest.raises(ValueError, match="valid"):
        forced_collision_orders(thin_box(4), 4, batches=1)
    with pytest.raises(ValueError, match="valid"):
        forced_collision_orders(thin_box(4), 4, batches=1000)
    with pytest.raises(ValueError, match="orders"):
        forced_collision_orders(thin_box(4), 1, batches=2, orders=3).summed(0)
