"""How line 13's weight is read (MSWeight): each switch does what its docstring says."""

import dataclasses

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.renderer import MSWeight, Renderer, RenderSettings
from mspsf.render.scene import Camera, PointLight, RenderScene
from mspsf.scene import HenyeyGreenstein, Medium


def _scene(scattering: float) -> RenderScene:
    return RenderScene(
        Medium(0.1 * scattering, scattering, HenyeyGreenstein(0.9)), (0, 0, 0), (100, 100, 100),
        lights=(PointLight((50, 60, 50), 1e3),),
        camera=Camera((50, -120, 50), (50, 50, 50), width=12, height=12),
    )  # fmt: skip


def _render(scattering: float, weight: MSWeight) -> tuple[np.ndarray, np.ndarray]:
    r = Renderer(_scene(scattering), RenderSettings(resolution=16, spp=2, ms_weight=weight))
    return r.single(0)[0], r.multiple(0)


def test_higher_order_share_is_one_minus_the_poisson_zero():
    r = Renderer(_scene(0.01), RenderSettings(resolution=8, spp=1))
    m = r.k.m
    ell = np.array([1e-6, 1e-3, 0.049, 0.051, 0.5, 3.0, 40.0])
    got = np.asarray(r._higher_orders(m.Float(ell)), dtype=np.float64)
    # P(N >= 1) for N ~ Poisson(ell) further events, in float64 with expm1
    want = -np.expm1(-ell)
    np.testing.assert_allclose(got, want, rtol=2e-4)


def test_excluding_single_scattering_makes_thin_media_second_order():
    """Multiple over single scattering must fall with the optical depth (about linearly) when single
    scattering is excluded, and stays near 1 when it is not: line 13 then repeats single scattering.
    The curvature term is off here: it suppresses thin media on its own (see the next test)."""
    ratios = {}
    for exclude in (True, False):
        w = MSWeight(exclude_single=exclude, curvature=False)
        r = [np.sum(ms) / np.sum(ss) for ss, ms in (_render(b, w) for b in (2e-3, 2e-4))]
        ratios[exclude] = r[0] / r[1]
    assert 6.0 < ratios[True] < 14.0  # depth down 10x: the second-order share down ~10x
    assert 0.7 < ratios[False] < 1.4


def test_default_weight_is_negligible_in_thin_media():
    ss, ms = _render(2e-4, MSWeight())  # optical depth 0.02 across the box
    assert np.sum(ms) < 1e-3 * np.sum(ss)


@pytest.mark.parametrize(
    "change", [{"curvature": False}, {"camera_leg": "absorption"}, {"exclude_single": False}]
)
def test_dropping_a_factor_only_brightens(change):
    base = _render(0.02, MSWeight())[1]
    brighter = _render(0.02, dataclasses.replace(MSWeight(), **change))[1]
    assert np.all(brighter >= base * (1 - 1e-5))
    assert brighter.sum() > 1.01 * base.sum()


@pytest.mark.parametrize("camera_leg", ["extinction", "absorption"])
def test_light_leg_twice_only_darkens(camera_leg):
    base = _render(0.02, MSWeight(camera_leg=camera_leg))[1]
    darker = _render(0.02, MSWeight(light_leg=True, camera_leg=camera_leg))[1]
    assert np.all(darker <= base * (1 + 1e-5))
    assert darker.sum() < 0.99 * base.sum()


def test_paper_reading_and_labels():
    assert MSWeight.paper() == MSWeight(light_leg=True, exclude_single=False)
    assert MSWeight().label == "default"
    assert MSWeight.paper().label == "light leg twice, single kept"


def test_bad_weight_is_refused():
    with pytest.raises(ValueError, match="camera_leg"):
        MSWeight(camera_leg="none")
    with pytest.raises(ValueError, match="ms_weight"):
        RenderSettings(ms_weight="paper")  # type: ignore[arg-type]
