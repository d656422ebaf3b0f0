"""The renderer models only what the scene needs, and each shortcut leaves the image alone."""

import dataclasses

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.renderer import MSWeight, Renderer, RenderSettings
from mspsf.render.scene import Camera, Occluder, PointLight, RenderScene
from mspsf.render.scenes import build_scene
from mspsf.render.shortcuts import measure_shortcuts
from mspsf.scene import HenyeyGreenstein, Medium

SETTINGS = RenderSettings(resolution=24, spp=2)


def _change(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2)))


@pytest.mark.parametrize("weight", [MSWeight(), MSWeight(curvature=False)])
def test_thin_haze_skips_multiple_scattering_within_one_percent(weight):
    scene = build_scene("haze", 16, 16)
    settings = dataclasses.replace(SETTINGS, ms_weight=weight)
    skipped = Renderer(scene, settings).render()
    forced = Renderer(scene, dataclasses.replace(settings, ms_skip=0.0)).render()
    assert skipped.info["multiple_skipped"] == [0] and forced.info["multiple_skipped"] == []
    assert np.all(skipped.multiple == 0) and np.any(forced.multiple > 0)
    assert _change(skipped.total, forced.total) < 0.01


def test_event_bound_covers_shadowed_voxels():
    """The bound must hold where the light is blocked too: the blurred light reaches those voxels."""
    b = 0.01
    scene = RenderScene(
        Medium(0.001, b, HenyeyGreenstein(0.9)), (0, 0, 0), (100, 100, 100),
        lights=(PointLight((5, 50, 50), 1e3),),
        camera=Camera((50, -120, 50), (50, 50, 50), width=8, height=8),
        occluders=(Occluder((20, -1, -1), (22, 101, 101)),),  # shadows everything beyond x = 22
    )  # fmt: skip
    r = Renderer(scene, RenderSettings(resolution=20, spp=1))
    centres = (np.arange(20) + 0.5) * 5.0
    x, y, z = np.meshgrid(centres, centres, centres, indexing="ij")
    farthest = np.sqrt((x - 5) ** 2 + (y - 50) ** 2 + (z - 50) ** 2).max()  # column = distance here
    assert r.max_events(0) >= b * (farthest + np.sqrt(3) * 100) * (1 - 1e-5)


def test_denser_room_keeps_multiple_scattering():
    r = Renderer(build_scene("room", 16, 16), SETTINGS)
    assert r.higher_order_bound(0) > 0.1
    assert r.render().info["multiple_skipped"] == []


def test_line_13_as_printed_is_never_skipped():
    settings = dataclasses.replace(SETTINGS, ms_weight=MSWeight.paper())
    assert Renderer(build_scene("haze", 16, 16), settings).render().info["multiple_skipped"] == []


def test_light_aimed_away_is_skipped_without_changing_the_image():
    scene = build_scene("spot", 16, 16)
    skipped = Renderer(scene, SETTINGS).render()
    every = Renderer(scene, dataclasses.replace(SETTINGS, light_skip=False)).render()
    assert skipped.info["skipped_lights"] == [1] and every.info["skipped_lights"] == []
    np.testing.assert_allclose(skipped.total, every.total, rtol=1e-6, atol=0)


def test_measure_shortcuts_rows():
    rows = measure_shortcuts(build_scene("haze", 12, 12), SETTINGS, repeats=1)
    assert [r["shortcut"] for r in rows] == ["closed form", "pyramid cut", "light skip", "multiple skip"]
    applies = {r["shortcut"]: r["applies"] for r in rows}
    assert applies == {"closed form": True, "pyramid cut": True, "light skip": False, "multiple skip": True}
    assert all(r["image change"] < 0.01 for r in rows)
    assert all(r["seconds with"] > 0 and r["seconds without"] > 0 for r in rows)
