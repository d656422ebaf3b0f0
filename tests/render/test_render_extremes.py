"""Extremes: empty density, optical depth 1e4, widths beyond the top level, lights outside the box,
the camera inside the medium: finite images, no NaN."""

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import Camera, DirectionalLight, Occluder, PointLight, RenderScene, SpotLight
from mspsf.render.weights import MSWeight
from mspsf.scene import DensityGrid, HenyeyGreenstein, Isotropic, Medium

CAM_OUT = Camera((50, -150, 50), (50, 50, 50), width=10, height=10)
CAM_IN = Camera((50, 20, 50), (50, 80, 60), width=10, height=10)


def _render(medium, light, camera=CAM_OUT, density=None, resolution=8, **kw):
    scene = RenderScene(medium, (0, 0, 0), (100, 100, 100), lights=(light,), camera=camera, density=density,
                        occluders=(Occluder((40, 40, 40), (60, 60, 45)),))  # fmt: skip
    renderer = Renderer(scene, RenderSettings(resolution=resolution, spp=1, **kw))
    result = renderer.render()
    for image in (result.emission, result.single, result.multiple):
        assert np.all(np.isfinite(image)) and image.min() >= 0
    return result, renderer


def test_empty_density_gives_black():
    result, _ = _render(Medium(0.01, 0.1), PointLight((50, 50, 50)), density=DensityGrid(np.zeros((4, 4, 4))))
    assert result.total.max() == 0


def test_no_scattering_gives_black():
    result, _ = _render(Medium(0.01, 0.0), PointLight((50, 50, 50)))
    assert result.single.max() == 0 and result.multiple.max() == 0


@pytest.mark.parametrize("camera", [CAM_OUT, CAM_IN])
def test_optical_depth_1e4(camera):
    result, _ = _render(Medium(1.0, 99.0, HenyeyGreenstein(0.9)), PointLight((50, 50, 80)), camera=camera)
    assert result.total.max() < 1e30


def test_widths_beyond_the_top_level():
    # almost no absorption, many mean free paths: w far exceeds the 1-voxel top of a 4^3 pyramid
    # the corrected reading: no diffuse field (the split default's forward part is g D = 0 for g = 0)
    result, renderer = _render(Medium(1e-9, 2.0, Isotropic()), DirectionalLight((0, 0, -1)), resolution=4,
                               ms_weight=MSWeight.corrected())  # fmt: skip
    data = renderer.prepare_light(0)
    assert renderer.max_width() > data.pyramid.widths[-1]
    assert data.pyramid.levels[-1].shape == (1, 1, 1)
    assert result.multiple.max() > 0


@pytest.mark.parametrize(
    "light",
    [
        PointLight((300, -200, 400), 1e4),
        SpotLight((50, 50, 300), (50, 50, 0), 1e4),
        DirectionalLight((0.3, 0.4, -1)),
        PointLight((50, 50, 50), 1e4, reference_radius=3.0),
    ],
)
@pytest.mark.parametrize("camera", [CAM_OUT, CAM_IN])
def test_lights_outside_and_inside_camera_inside(light, camera):
    result, _ = _render(Medium(0.001, 0.02, HenyeyGreenstein(0.8)), light, camera=camera)
    assert result.single.max() > 0 and result.multiple.max() > 0


def test_light_that_misses_the_box():
    spot = SpotLight((500, 500, 500), (1000, 1000, 1000), 1e4)  # points away from the medium
    result, _ = _render(Medium(0.001, 0.02), spot)
    assert result.single.max() == 0 and result.multiple.max() == 0
    assert result.info["skipped_lights"] == [0]
    assert result.timings["single"] == 0 and result.timings["multiple"] == 0


def test_backward_scattering_is_refused():
    with pytest.raises(ValueError, match=r"phase g = -0\.5"):
        _render(Medium(0.01, 0.1, HenyeyGreenstein(-0.5)), PointLight((50, 50, 50)))
