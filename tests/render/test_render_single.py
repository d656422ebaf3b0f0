"""Single scattering of the PSF renderer vs Mitsuba volpath with max_depth = 2 (exactly single
scattering), on small homogeneous scenes with lights outside the medium (so volpath has finite
variance).

Statistic: the relative difference of the image sum and of each quadrant's sum, divided by its
standard error (PSF: spread over 8 seeds; volpath: over 16 batches); |z| < 4.5 for all five. With
about 20 degrees of freedom in the error estimates, one |z| exceeds 4.5 by chance with probability
about 2e-4, so the family of five at about 99.9 % confidence. Independent of the code's output: the
reference is Mitsuba's own path tracer.
"""

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.mitsuba_ref import reference
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import Camera, DirectionalLight, Occluder, PointLight, RenderScene, SpotLight
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium

LIGHTS = {
    "point": PointLight((130, 20, 120), 2e4),
    "spot": SpotLight((50, 50, 140), (50, 50, 0), 2e4, 25, 15),
    "directional": DirectionalLight((-0.3, 0.2, -1), 1.0),
}


def _scene(light, density=None, size=24):
    return RenderScene(
        Medium(0.002, 0.01, HenyeyGreenstein(0.5)), (0, 0, 0), (100, 100, 100), density=density,
        lights=(light,), camera=Camera((20, -150, 70), (50, 50, 50), width=size, height=size),
        occluders=(Occluder((40, 40, 40), (70, 60, 50)),),
    )  # fmt: skip


def _z_scores(scene, seeds=8, spp=8, ref_spp=64, ref_batches=16):
    ours = np.stack(
        [Renderer(scene, RenderSettings(resolution=32, spp=spp, multiple=False, seed=s)).render().single
         for s in range(seeds)]
    )  # fmt: skip
    ref = reference(scene, ref_spp, ref_batches, max_depth=2, seed=5, cache=False)
    h, w = ref.mean.shape
    regions = [(slice(None), slice(None))] + [
        (slice(i * h // 2, (i + 1) * h // 2), slice(j * w // 2, (j + 1) * w // 2))
        for i in (0, 1)
        for j in (0, 1)
    ]
    zs, rels = [], []
    for r in regions:
        a = ours[:, r[0], r[1]].sum(axis=(1, 2))
        b = ref.mean[r].sum()
        err_a = a.std(ddof=1) / np.sqrt(seeds)
        err_b = np.sqrt((ref.stderr[r] ** 2).sum())  # pixels of one batch are independent
        zs.append((a.mean() - b) / np.hypot(err_a, err_b))
        rels.append(a.mean() / b - 1)
    return np.array(zs), np.array(rels)


@pytest.mark.parametrize("kind", sorted(LIGHTS))
def test_single_scattering_matches_volpath_depth2(kind):
    z, rel = _z_scores(_scene(LIGHTS[kind]))
    assert np.all(np.abs(z) < 4.5), (z, rel)
    assert abs(rel[0]) < 0.02  # and the whole image within 2 %


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["point", "directional"])
def test_single_scattering_matches_volpath_depth2_heterogeneous(kind):
    x = np.linspace(-1, 1, 16)
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    rho = 2 * np.exp(-2 * (X**2 + (Y - 0.3) ** 2 + Z**2))
    rho[[0, -1]] = 0
    rho[:, [0, -1]] = 0
    rho[:, :, [0, -1]] = 0
    z, rel = _z_scores(_scene(LIGHTS[kind], DensityGrid(rho), size=32), seeds=8, spp=16, ref_spp=256)
    assert np.all(np.abs(z) < 4.5), (z, rel)
    assert abs(rel[0]) < 0.02
