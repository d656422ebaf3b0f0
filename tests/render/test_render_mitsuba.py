"""The Mitsuba translation of a render scene (the reference renderer sees the same scene)."""

import json
import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics, resolved_rmse
from mspsf.render.mitsuba_ref import NO_ROULETTE, mitsuba_scene_dict
from mspsf.render.scenes import build_scene


def test_room_translation():
    scene = build_scene("room", 8, 8)
    d = mitsuba_scene_dict(scene, max_depth=2)
    assert d["integrator"] == {"type": "volpath", "max_depth": 2, "rr_depth": NO_ROULETTE}
    light = scene.lights[0]
    sphere = d["light_0"]
    assert sphere["type"] == "sphere" and sphere["radius"] == light.reference_radius
    radiance = sphere["emitter"]["radiance"]["value"]
    assert radiance * math.pi * light.reference_radius**2 == pytest.approx(light.intensity)  # same power
    assert sphere["exterior"]["id"] == "medium"  # the light sits inside the medium
    assert d["sensor"]["medium"]["id"] == "medium"  # so does the camera
    assert d["medium"]["type"] == "homogeneous"
    assert d["medium"]["sigma_t"] == pytest.approx(scene.medium.extinction)


def test_heterogeneous_translation():
    scene = build_scene("cloud", 8, 8, 8)
    d = mitsuba_scene_dict(scene)
    medium = d["medium"]
    assert medium["type"] == "heterogeneous" and medium["sigma_t"]["filter_type"] == "nearest"
    assert medium["scale"] == pytest.approx(scene.medium.extinction)
    zyx = scene.density.values.transpose(2, 1, 0)  # Mitsuba's grid axes are z, y, x
    grid = np.array(medium["sigma_t"]["grid"]).reshape(zyx.shape)
    np.testing.assert_allclose(grid, zyx, rtol=1e-6)
    assert "medium" not in d["sensor"]


def test_metrics_subtract_reference_noise():
    rng = np.random.default_rng(3)
    truth = rng.random((64, 64)) + 1.0
    noise = 0.05 * truth
    ref = truth + noise * rng.standard_normal(truth.shape)
    m = image_metrics(truth, ref, noise)
    assert m["rel_rmse_raw"] == pytest.approx(0.05, rel=0.05)
    # the exact image scores ~0 once the reference noise is taken out: below 0.01 or unresolved (NaN)
    assert m["rel_rmse"] < 0.01 if m["rel_rmse_resolved"] else np.isnan(m["rel_rmse"])
    assert abs(m["rel_bias"]) < 3 * m["rel_bias_err"]


def test_an_unresolved_rmse_is_nan_with_its_bound_and_a_check_that_needs_it_fails():
    """Where the difference is within the reference noise, ``rel_rmse`` is NaN (not 0, which any bound
    reads as perfect) with ``rel_rmse_bound`` the noise beside it; :func:`resolved_rmse` refuses it. An
    image 20 % off with 1 % noise is resolved: 0.2."""
    reference = np.ones((8, 8))
    within = image_metrics(np.full((8, 8), 1.01), reference, np.full((8, 8), 0.05))
    assert np.isnan(within["rel_rmse"]) and within["rel_rmse_bound"] == pytest.approx(0.05)
    assert json.loads(json.dumps(within))["rel_rmse"] != 0.0  # stored as NaN in metrics.json
    with pytest.raises(ValueError, match="unresolved"):
        resolved_rmse(within, "enclosure")
    off = image_metrics(np.full((8, 8), 1.2), reference, np.full((8, 8), 0.01))
    assert resolved_rmse(off) == pytest.approx(np.sqrt(0.04 - 0.0001))
