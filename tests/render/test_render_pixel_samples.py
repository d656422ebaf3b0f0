"""The camera's samples per pixel (``Kernels.pixel_samples``): one per stratum, uniform in the pixel, and
the single scattering they give equal to a dense deterministic quadrature over each pixel's area.

The quadrature (numpy, independent of the renderer's code): a homogeneous box with the camera and a
point light inside it, the light just right of the image so that the edge pixels see single scattering
vary as ``1 / D`` across them (``D`` the ray's distance from the light); per pixel 24 x 24 sub-pixel
rays, each integrated in the equiangular variable ``theta`` (``t = t_c + D tan(theta)``, in which the
integrand ``b I e^{-c (t + r)} HG / D`` has no peak) at 600 midpoints. The statistic: per pixel and
for the image's sum, ``z = (mean of the renderer's seeds - quadrature) / their standard error`` (16
seeds, 8 spp). On 10 seed sets drawn at random (2026-12-24) the largest pixel ``|z|`` of the 64 was
1.98-3.22 stratified and 2.20-3.64 unstratified, the sum's ``z`` -0.80..+2.56 and -2.15..+2.39; the
bound is 5 (``t`` with 15 degrees of freedom: about 1 % that one of 64 pixels passes it by chance). A
sampler that misplaces its samples fails it (3 of those seed sets): the strata's centres without the
jitter (largest ``|z|`` 94-133; the two pixels nearest the light -2.1 %) and x divided by the y
strata (8 spp: the samples in the pixel's left half; largest ``|z|`` 56-74, the right column -4 to
-29 %).
"""

import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.kernels import Kernels, pixel_strata
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import Camera, PointLight, RenderScene
from mspsf.scene import HenyeyGreenstein, Medium

SPP, SEEDS, SIZE = 8, 16, 8
MEDIUM = Medium(0.00002, 0.0002, HenyeyGreenstein(0.7))
LIGHT = PointLight((140.0, 110.0, 100.0), 1.0e4)  # 0.4 pixel right of the image's edge
SAMPLES = Kernels.pixel_samples  # the sampler as written (the wrong ones below start from it)


def _scene() -> RenderScene:
    camera = Camera((100.0, 10.0, 100.0), (100.0, 200.0, 100.0), fov=40.0, width=SIZE, height=SIZE)
    return RenderScene(MEDIUM, (0, 0, 0), (200, 200, 200), lights=(LIGHT,), camera=camera)


def _quadrature(scene: RenderScene, sub: int = 24, n_theta: int = 600) -> np.ndarray:
    """Each pixel's mean single scattering: ``sub`` x ``sub`` midpoint rays, each by the midpoint rule
    in the equiangular angle over the ray's span in the box."""
    cam = scene.camera
    right, up, forward = cam.frame()
    tx = math.tan(math.radians(cam.fov) / 2)
    u = (np.arange(cam.width * sub) + 0.5) / sub  # pixel units
    v = (np.arange(cam.height * sub) + 0.5) / sub
    sx = (2 * u / cam.width - 1) * tx
    sy = (1 - 2 * v / cam.height) * tx * cam.height / cam.width
    d = forward + right * sx[None, :, None] + up * sy[:, None, None]
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    o, light = np.array(cam.origin), np.array(LIGHT.position)
    with np.errstate(divide="ignore"):
        inv = 1.0 / d
    t_exit = np.min(np.maximum((np.array(scene.box_min) - o) * inv, (np.array(scene.box_max) - o) * inv), -1)
    t_c = (light - o) @ np.moveaxis(d, -1, 0).reshape(3, -1)
    t_c = t_c.reshape(t_exit.shape)
    dist = np.linalg.norm(o + d * t_c[..., None] - light, axis=-1)
    lo, hi = np.arctan((0 - t_c) / dist), np.arctan((t_exit - t_c) / dist)
    f = (np.arange(n_theta) + 0.5) / n_theta
    theta = lo[..., None] + (hi - lo)[..., None] * f
    t = t_c[..., None] + dist[..., None] * np.tan(theta)
    r = dist[..., None] / np.cos(theta)
    cos = -np.sin(theta)  # between the light's direction at the point and the direction to the camera
    g = MEDIUM.phase.g
    hg = (1 - g * g) / (4 * np.pi * (1 + g * g - 2 * g * cos) ** 1.5)
    c = MEDIUM.absorption + MEDIUM.scattering
    integrand = MEDIUM.scattering * LIGHT.intensity * np.exp(-c * (t + r)) * hg / dist[..., None]
    ray = integrand.mean(-1) * (hi - lo)
    return ray.reshape(cam.height, sub, cam.width, sub).mean(axis=(1, 3))


def _z(seeds: range, stratified: bool = True) -> tuple[float, float, np.ndarray]:
    """(largest |z| over the pixels, the whole image's z, each pixel's relative difference) against the
    quadrature."""
    scene = _scene()
    images = np.stack([
        Renderer(scene, RenderSettings(resolution=32, spp=SPP, seed=s, multiple=False, stratified=stratified))
        .render().single for s in seeds
    ])  # fmt: skip
    exact = _quadrature(scene)
    z = (images.mean(0) - exact) / (images.std(0, ddof=1) / math.sqrt(len(seeds)))
    sums = images.sum(axis=(1, 2))
    z_whole = (sums.mean() - exact.sum()) / (sums.std(ddof=1) / math.sqrt(len(seeds)))
    return float(np.abs(z).max()), float(z_whole), images.mean(0) / exact - 1


def test_pixel_strata():
    assert [pixel_strata(n) for n in (1, 4, 7, 8, 12, 16)] == [(1, 1), (2, 2), (1, 7), (2, 4), (3, 4), (4, 4)]


@pytest.mark.parametrize("spp", [4, 8, 6])
def test_one_sample_per_stratum(spp):
    """Each pixel's samples lie in that pixel, one in each of its strata (unstratified ones do not)."""
    scene = RenderScene(MEDIUM, (0, 0, 0), (200, 200, 200), lights=(LIGHT,),
                        camera=Camera((100, 10, 100), (100, 200, 100), width=5, height=3))  # fmt: skip
    nx, ny = pixel_strata(spp)

    def cells(stratified: bool) -> tuple[np.ndarray, np.ndarray]:
        px, py, _ = Kernels(scene).pixel_samples(spp, seed=3, stratified=stratified)
        px, py = (np.asarray(a, dtype=np.float64).reshape(3, 5, spp) for a in (px, py))
        inside = (np.floor(px) == np.arange(5)[None, :, None]) & (np.floor(py) == np.arange(3)[:, None, None])
        cell = np.floor((px % 1) * nx) + nx * np.floor((py % 1) * ny)
        return inside, np.sort(cell, axis=-1)

    inside, cell = cells(True)
    assert inside.all()
    assert (cell == np.arange(spp)).all()
    inside, cell = cells(False)
    assert inside.all() and not (cell == np.arange(spp)).all()


@pytest.mark.parametrize("stratified", [True, False])
def test_single_scattering_matches_quadrature(stratified):
    worst, whole, _ = _z(range(SEEDS), stratified)
    assert worst < 5 and abs(whole) < 5, (worst, whole)


def _centres(self, spp, seed, stratified=True):
    """Wrong on purpose: the strata's centres, no jitter."""
    px, py, rng = SAMPLES(self, spp, seed, stratified)
    nx, ny = pixel_strata(spp)
    dr = self.dr
    return (dr.floor(px * nx) + 0.5) / nx, (dr.floor(py * ny) + 0.5) / ny, rng


def _swapped(self, spp, seed, stratified=True):
    """Wrong on purpose: x's stratum divided by the y strata (8 spp: 2 x 4 becomes the left half)."""
    px, py, rng = SAMPLES(self, spp, seed, stratified)
    nx, ny = pixel_strata(spp)
    dr = self.dr
    return dr.floor(px) + (px - dr.floor(px)) * nx / ny, py, rng


@pytest.mark.parametrize("wrong", [_centres, _swapped])
def test_quadrature_check_rejects_misplaced_samples(monkeypatch, wrong):
    monkeypatch.setattr(Kernels, "pixel_samples", wrong)
    worst, whole, _ = _z(range(SEEDS))
    assert worst > 5, (worst, whole)
