"""The error split (``mspsf.render.error_split``): the parts and regions add up, and each part
catches the error it is meant to (a deliberately wrong multiple-scattering image shows up only there)."""

import numpy as np

from mspsf.render.error_split import REGIONS, error_split, pixel_regions
from mspsf.render.renderer import Renderer, RenderResult, RenderSettings
from mspsf.render.scenes import build_scene


def _images(shape=(6, 6)):
    rng = np.random.default_rng(5)
    depth2 = rng.uniform(1.0, 2.0, shape)
    full = depth2 + rng.uniform(0.5, 1.0, shape)
    regions = rng.integers(0, len(REGIONS), shape)
    return full, depth2, regions


def test_wrong_multiple_scattering_is_found_in_the_multiple_part_only():
    full, depth2, regions = _images()
    psf = RenderResult(np.zeros_like(full), depth2.copy(), 1.5 * (full - depth2))
    out = error_split(psf, full, depth2, regions, np.zeros_like(full), np.ones(full.shape, bool))
    assert out["single_part"] == 0.0
    assert np.isclose(out["ms_bias"], 0.5) and np.isclose(out["multiple_part"], out["whole"])
    assert np.isclose(out["multiple_part_level_matched"], 0.0, atol=1e-12)  # a pure level error
    assert np.isclose(sum(r["whole_share"] for r in out["regions"].values()), 1.0)
    assert np.isclose(sum(r["ms_ref_share"] for r in out["regions"].values()), 1.0)


def test_wrong_single_scattering_is_found_in_the_single_part():
    full, depth2, regions = _images()
    psf = RenderResult(np.zeros_like(full), 0.9 * depth2, full - depth2)
    out = error_split(psf, full, depth2, regions, np.zeros_like(full), np.ones(full.shape, bool))
    assert out["multiple_part"] == 0.0 and np.isclose(out["single_part"], out["whole"])


def test_regions_of_the_spot():
    """The spot's camera sees past the box at the image corners (its 45 degree view is 580 mm wide at
    the box's front face, the box 500 mm) and through it in the centre; the top of the box (optical
    depth to the light below 1) is lit, its lower part deep."""
    scene = build_scene("spot", 16, 16, 8)
    data = Renderer(scene, RenderSettings(resolution=8, spp=1, multiple=False)).prepare_light(0)
    regions = pixel_regions(scene, data.column, data.grid.h)
    assert regions[0, 0] == regions[-1, -1] == 0 and regions[8, 8] != 0
    assert {0, 1, 2} <= set(np.unique(regions))
