"""How the multiple-scattering contribution is read (MSWeight): each switch does what its docstring says."""

import dataclasses

import numpy as np
import pytest
from scipy import integrate

import mspsf  # noqa: F401
from mspsf.render.marching import share_after_first_event
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import Camera, PointLight, RenderScene
from mspsf.render.weights import MSWeight, corner_ell, scattered_share, transport_coefficient
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium

PAPER = MSWeight.paper()


def _scene(scattering: float, density: DensityGrid | None = None) -> RenderScene:
    return RenderScene(
        Medium(0.1 * scattering, scattering, HenyeyGreenstein(0.9)), (0, 0, 0), (100, 100, 100),
        density=density, lights=(PointLight((50, 60, 50), 1e3),),
        camera=Camera((50, -120, 50), (50, 50, 50), width=12, height=12),
    )  # fmt: skip


def _render(scattering: float, weight: MSWeight, density=None) -> tuple[np.ndarray, np.ndarray]:
    r = Renderer(_scene(scattering, density), RenderSettings(resolution=16, spp=2, ms_weight=weight))
    return r.single(0)[0], r.multiple(0)


def test_scattered_share_is_the_first_event_integral():
    """b T(col) = int_0^col b e^{-c u} e^{-kappa (col - u)} du (quadrature), on the host and in Dr.Jit."""
    a, b, g = 0.001, 0.02, 0.8
    c, kappa = a + b, transport_coefficient(a, b, g)
    assert kappa == pytest.approx(a + b * (1 - g))
    cols = np.array([1e-4, 0.3, 5.0, 60.0, 400.0])
    want = [integrate.quad(lambda u, x=x: b * np.exp(-c * u - kappa * (x - u)), 0, x)[0] for x in cols]
    np.testing.assert_allclose(scattered_share(cols, a, b, g), want, rtol=1e-9)
    r = Renderer(dataclasses.replace(_scene(b), medium=Medium(a, b, HenyeyGreenstein(g))),
                 RenderSettings(resolution=4, spp=1))  # fmt: skip
    got = np.asarray(share_after_first_event(r.k, r.k.m.Float(cols), kappa), dtype=np.float64)
    np.testing.assert_allclose(got, want, rtol=2e-5)
    # g -> 0: kappa -> c and the share is b col e^{-c col} (the paper's attenuation times ell)
    np.testing.assert_allclose(scattered_share(cols, a, b, 0.0), b * cols * np.exp(-c * cols), rtol=1e-9)
    # the split's forward part: g b T(col) + e^{-c col} = e^{-kappa col}, the transport approximation's
    # reduced beam (c - kappa = g b); with all of b U forward (no split) it is more than that
    np.testing.assert_allclose(g * scattered_share(cols, a, b, g) + np.exp(-c * cols), np.exp(-kappa * cols))
    assert np.all(scattered_share(cols, a, b, g) + np.exp(-c * cols) > np.exp(-kappa * cols))


def test_corner_ell_adds_one_event():
    ell = np.array([1e-5, 0.1, 1.0, 10.0, 300.0])
    x = corner_ell(ell)
    np.testing.assert_allclose(x / -np.expm1(-x), 1.0 + ell / -np.expm1(-ell), rtol=1e-9)


@pytest.mark.parametrize("weight", [MSWeight.corrected(), MSWeight()])
def test_excluding_single_scattering_makes_thin_media_second_order(weight):
    """Multiple over single scattering falls with the optical depth (about linearly) when single
    scattering is excluded (the similarity readings: the corrected one and the default); it stays near 1
    when it is not: line 13 as printed (without the curvature term) repeats single scattering."""
    kept = dataclasses.replace(PAPER, curvature=False)
    ratios = {}
    for w in (weight, kept):
        r = [np.sum(ms) / np.sum(ss) for ss, ms in (_render(b, w) for b in (2e-3, 2e-4))]
        ratios[w] = r[0] / r[1]
    assert 6.0 < ratios[weight] < 14.0  # depth down 10x: the second-order share down ~10x
    assert 0.7 < ratios[kept] < 1.4


def test_dropping_the_curvature_term_only_brightens():
    base = _render(0.02, PAPER)[1]
    brighter = _render(0.02, dataclasses.replace(PAPER, curvature=False))[1]
    assert np.all(brighter >= base * (1 - 1e-5))
    assert brighter.sum() > 1.01 * base.sum()


def test_camera_leg_events_only_brighten():
    """Both legs' transport (e^{-kappa col1} >= e^{-c col1}, plus the first events on the camera leg)
    is at least the corrected reading's exact camera leg, pixel by pixel."""
    base = _render(0.02, MSWeight.corrected())[1]
    both = _render(0.02, dataclasses.replace(MSWeight.corrected(), camera_leg="transport"))[1]
    assert np.all(both >= base * (1 - 1e-5))
    assert both.sum() > 1.05 * base.sum()


def test_sources_agree_in_homogeneous_media_only():
    """Eq. 16 (blur b L) and eq. 17 (blur L, b at the sample) are the same in a homogeneous medium;
    with density only in half the box, eq. 17 also blurs the light of the empty half into the medium."""
    for maker in (MSWeight.corrected, MSWeight.paper):
        eq16, eq17 = (_render(0.02, maker(source))[1] for source in ("eq16", "eq17"))
        np.testing.assert_allclose(eq16, eq17, rtol=1e-4, atol=1e-6 * eq17.max())
    half = np.zeros((8, 8, 8))
    half[:, :, :4] = 1.0  # medium in the lower half; the light (z = 50) sits on its top face
    eq16, eq17 = (_render(0.05, MSWeight.corrected(s), DensityGrid(half))[1] for s in ("eq16", "eq17"))
    assert abs(eq17.sum() / eq16.sum() - 1) > 0.05


def test_named_readings_and_labels():
    assert MSWeight.READINGS == ("paper", "both_legs", "corrected", "ordinates")
    assert MSWeight() == MSWeight.ordinates()
    assert MSWeight.corrected() == MSWeight(
        source="eq16", angular="poisson", diffuse=False, blur_path="whole"
    )
    assert MSWeight.both_legs() == dataclasses.replace(
        MSWeight.corrected(), camera_leg="transport", corner=False, angular="tw"
    )
    assert MSWeight.paper() == MSWeight("extinction", "eq17", "extinction", True, False, "tw", False, "whole")
    assert MSWeight.paper().label == "paper, eq17"
    assert MSWeight.both_legs("eq17").label == "both_legs, eq17"
    assert MSWeight().label == "ordinates, eq17"
    assert MSWeight.corrected("eq17").label == "corrected, eq17"
    assert MSWeight().light_volumes == ("scattered",)
    assert MSWeight.corrected().light_volumes == ("scattered",)
    assert MSWeight.both_legs().light_volumes == ("scattered", "unscattered")
    assert PAPER.light_volumes == ("unscattered",)
    assert dataclasses.replace(PAPER, curvature=False).label == "paper, eq17, curvature False"


def test_forward_fraction_is_the_split_of_the_reading():
    """The forward part keeps ``g^order`` of each event with the diffuse light (order 2: the
    delta-Eddington split) and ``g`` without it (the transport approximation)."""
    assert MSWeight().forward_fraction(0.8) == pytest.approx(0.64)
    assert MSWeight().forward_fraction(0.8, 6) == pytest.approx(0.8**6)
    assert MSWeight.corrected().forward_fraction(0.8) == pytest.approx(0.8)


@pytest.mark.parametrize(
    "kwargs, name",
    [({"camera_leg": "none"}, "camera_leg"), ({"camera_leg": "absorption"}, "camera_leg"),
     ({"source": "eq15"}, "source"), ({"transport": "diffusion"}, "transport"),
     ({"angular": "exact"}, "angular"), ({"camera_leg": "transport"}, "diffuse"),
     ({"transport": "extinction"}, "diffuse"), ({"angular": "poisson"}, "angular 'poisson'"),
     ({"blur_path": "camera"}, "blur_path"),
     ({"camera_leg": "transport", "diffuse": False, "angular": "tw"}, "blur_path"),
     ({"angular": "collimated", "corner": False}, "corner"), ({"diffuse": False}, "angular 'collimated'")],
)  # fmt: skip
def test_bad_weight_is_refused(kwargs, name):
    with pytest.raises(ValueError, match=name):
        MSWeight(**kwargs)


def test_bad_settings_weight_is_refused():
    with pytest.raises(ValueError, match="ms_weight"):
        RenderSettings(ms_weight="paper")  # type: ignore[arg-type]


@pytest.mark.parametrize("value", [1, 65, 4.0, True])
def test_bad_split_order_is_refused(value):
    with pytest.raises(ValueError, match="split_order"):
        RenderSettings(split_order=value)


@pytest.mark.parametrize("value", [4, 2000, 64.5])
def test_bad_directions_are_refused(value):
    with pytest.raises(ValueError, match="directions"):
        RenderSettings(directions=value)


def test_an_ordinates_solve_too_large_is_refused():
    """voxels x directions above MAX_VALUES (2^25) is refused for the diffuse light, counted on the
    diffuse grid's real dims: a 128 x 128 x 64 grid with 64 directions is 2^26; 128 x 64 x 64 fits."""
    medium = Medium(0.001, 0.01, HenyeyGreenstein(0.8))
    cam = Camera((50, -200, 50), (50, 50, 50), fov=40.0, width=4, height=4)
    light = (PointLight((50, 50, 80), 1.0),)
    settings = RenderSettings(resolution=128, diffuse_resolution=128, directions=64)
    with pytest.raises(ValueError, match="voxels x directions"):
        Renderer(RenderScene(medium, (0, 0, 0), (100, 100, 50), lights=light, camera=cam), settings)
    Renderer(RenderScene(medium, (0, 0, 0), (100, 50, 50), lights=light, camera=cam), settings)
    Renderer(
        RenderScene(medium, (0, 0, 0), (100, 100, 50), lights=light, camera=cam),
        dataclasses.replace(settings, ms_weight=MSWeight.corrected()),
    )  # without the diffuse light there is no radiance per direction
