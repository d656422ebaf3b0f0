"""Validation of the render scene objects and the procedural scenes."""

import numpy as np
import pytest
from scipy import ndimage

import mspsf  # noqa: F401  (sets up libLLVM before Dr.Jit)
from mspsf.render.kernels import Kernels
from mspsf.render.renderer import RenderSettings
from mspsf.render.scene import Camera, DirectionalLight, Occluder, PointLight, RenderScene, SpotLight
from mspsf.render.scenes import SCENES, build_scene
from mspsf.render.side_by_side import light_mask, sphere_footprint
from mspsf.scene import Medium


def _scene(**kw):
    base = dict(
        medium=Medium(0.001, 0.01),
        box_min=(0, 0, 0),
        box_max=(100, 100, 100),
        lights=(PointLight((50, 50, 50)),),
        camera=Camera((50, -200, 50), (50, 50, 50), width=8, height=8),
    )
    base.update(kw)
    return RenderScene(**base)


@pytest.mark.parametrize(
    ("build", "words"),
    [
        (lambda: PointLight((0, 0, 0), intensity=-1), ["light intensity", "-1"]),
        (lambda: PointLight((0, 0, np.nan)), ["light position"]),
        (lambda: PointLight((0, 0, 0), reference_radius=-2), ["reference_radius", "-2"]),
        (lambda: SpotLight((0, 0, 0), (0, 0, 1), cutoff_angle=95), ["cutoff_angle", "95"]),
        (lambda: SpotLight((0, 0, 0), (0, 0, 1), cutoff_angle=20, beam_width=30), ["beam_width", "30"]),
        (lambda: SpotLight((0, 0, 0), (0, 0, 0)), ["direction", "zero length"]),
        (lambda: DirectionalLight((0, 0, 0)), ["direction", "zero length"]),
        (lambda: Occluder((0, 0, 0), (1, -1, 1)), ["occluder min", "max"]),
        (lambda: Camera((0, 0, 0), (0, 0, 1)), ["up", "parallel"]),
        (lambda: Camera((0, 0, 0), (1, 0, 0), width=0), ["width", "0"]),
        (lambda: Camera((0, 0, 0), (1, 0, 0), fov=180), ["fov", "180"]),
        (lambda: _scene(box_max=(100, 0, 100)), ["box_min", "box_max"]),
        (lambda: _scene(lights=()), ["lights", "empty"]),
        (lambda: _scene(medium="fog"), ["medium", "fog"]),
        (lambda: _scene(density=np.full((2, 2, 2), -1.0)), ["density", "negative"]),
        (lambda: RenderSettings(resolution=1), ["resolution", "1"]),
        (lambda: RenderSettings(step_scale=0), ["step_scale", "0"]),
        (lambda: build_scene("teapot"), ["scene", "teapot", "room"]),
    ],
)
def test_bad_values_name_parameter_value_and_range(build, words):
    with pytest.raises(ValueError) as info:
        build()
    message = str(info.value)
    for word in words:
        assert word in message


@pytest.mark.parametrize("name", sorted(SCENES))
def test_scenes_are_deterministic_and_valid(name):
    a, b = build_scene(name, 16, 12, 16), build_scene(name, 16, 12, 16)
    assert a.digest() == b.digest()
    assert (a.camera.width, a.camera.height) == (16, 12)
    if a.density is not None:
        assert a.density.shape == (16, 16, 16)
        assert a.density.maximum == pytest.approx(1.0)


@pytest.mark.parametrize("name, width", [("haze", 64), ("room", 16), ("enclosure", 64)])
def test_sphere_footprint_holds_every_pixel_a_sample_sees_the_sphere_in(name, width):
    """Against 1024 random camera samples per pixel: every pixel one of them sees a reference sphere
    through is in the footprint, and the footprint reaches at most one pixel beyond those pixels (it
    bounds each pixel by a cone). The haze's 2 mm sphere at 64x64 covers about 9 % of a pixel: a 4 spp
    probe, the masks' only source before, missed it in the trade-off's run."""
    scene = build_scene(name, width, width, 8)
    kernels = Kernels(scene)
    origins, directions, _ = kernels.camera_rays(1024, seed=2, stratified=False)
    seen = kernels.reduce_pixels(kernels.sphere_hit(origins, directions)[1] + 0.0 * origins[0], 1024) > 0
    footprint = sphere_footprint(scene)
    assert seen.any() and not (seen & ~footprint).any()
    assert not (footprint & ~ndimage.binary_dilation(seen)).any()
    assert not light_mask(np.zeros(seen.shape), scene)[seen].any()
