"""The multiple-scattering image against volpath on two small scenes, each within a stated bound.

The reference is :func:`mspsf.render.mitsuba_ref.multiple_reference` (volpath full minus
``max_depth = 2`` with the same seeds: exactly the paths with two or more events), fixed seeds. The
bound is on the mean relative bias of the multiple-scattering image, ``sum (x - r) / sum r``: the
default reading must lie inside it with two standard errors to spare (about 95 % confidence), and the
readings that the bound is meant to reject outside it by more than two standard errors, so that
every run shows the check able to fail.

Measured (renderer 32^3 light grid and diffuse grid, 2 spp; this file's seeds):

- thin: a 200 mm box of optical depth 0.55 (HG g = 0.9) with a small point light 30 mm above it,
  seen from the side, 16x16, volpath 8 x 2048 spp: the default (ordinates) -6.5 +- 3.9 %; the collimated
  reading (the default before it) -13.4 % (without the first flight -19.9 %, with the Poisson turn
  +7.2 %), the split reading (the default before that)
  +0.7 %, the diffusive reading -1.8 %, the corrected reading without the diffuse field -5.2 %; the
  similarity transport on both legs counts the camera leg's events twice near the light (+42 %), the
  previous default is too dark (-58 %), the printed weight too bright (+295 %). Bound +-25 % (the
  issue's target).
- dense: the plume at 16x16 (optical depth up to 3), volpath 4 x 256 spp: the default -8.8 +- 3.0 %; the
  collimated reading -5.3 % (without the first flight -29.6 %: flux-limited diffusion alone is too dark
  in this transport-thin plume; with the Poisson turn +16.6 %; with the P1 radiance -6.2 %); the split
  reading -7.7 % (-9.0 % with the P1 radiance of the diffuse field, -21.3 % with it on 16^3 grids); the
  diffusive reading -13.3 % (with eq. 17's source -35 %: the first event's share 1 - g is what it
  lacks), without the diffuse field (the corrected reading) -36 %, both legs -47 %, the previous and
  printed readings -94 % and -96 %. Bound +-25 % (the issue's target).
"""

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import multiple_reference
from mspsf.render.renderer import RenderSettings, render
from mspsf.render.scene import Camera, PointLight, RenderScene
from mspsf.render.scenes import build_scene
from mspsf.render.weights import MSWeight
from mspsf.scene import HenyeyGreenstein, Medium


def _thin() -> RenderScene:
    return RenderScene(
        Medium(0.00025, 0.0025, HenyeyGreenstein(0.9)), (0, 0, 0), (200, 200, 200),
        lights=(PointLight((100.0, 120.0, 230.0), 1e3),),
        camera=Camera((100.0, -260.0, 110.0), (100.0, 100.0, 110.0), fov=50.0, width=16, height=16),
        name="thin",
    )  # fmt: skip


def _dense() -> RenderScene:
    return build_scene("plume", 16, 16, 16)


CASES = {
    "thin": (_thin, 2048, 8, 0.25, ("previous", "paper", "both_legs")),
    "dense": (_dense, 256, 4, 0.25, ("previous", "paper", "both_legs", "corrected", "diffusive eq17")),
}


@pytest.fixture(scope="module")
def references():
    return {name: multiple_reference(make(), spp, n, seed=3) for name, (make, spp, n, _, _) in CASES.items()}


def _bias(scene: RenderScene, weight: MSWeight, ref) -> tuple[float, float]:
    psf = render(scene, RenderSettings(resolution=32, spp=2, ms_weight=weight, ms_skip=0.0))
    m = image_metrics(psf.multiple, ref.mean, ref.stderr)
    return m["rel_bias"], m["rel_bias_err"]


@pytest.mark.parametrize("case", list(CASES))
def test_default_multiple_scattering_is_within_its_bound(case, references):
    make, _, _, bound, _ = CASES[case]
    bias, err = _bias(make(), MSWeight(), references[case])
    assert err < 0.1  # the reference resolves the bias
    assert abs(bias) + 2 * err <= bound, f"{case}: bias {bias:+.3f} +- {err:.3f}, bound {bound}"


@pytest.mark.parametrize("case, reading", [(c, r) for c, (*_, rejected) in CASES.items() for r in rejected])
def test_rejected_readings_fall_outside_the_bound(case, reading, references):
    make, _, _, bound, _ = CASES[case]
    name, *source = reading.split()  # "name" or "name source"
    bias, err = _bias(make(), getattr(MSWeight, name)(*source), references[case])
    assert abs(bias) - 2 * err > bound, f"{case} {reading}: bias {bias:+.3f} +- {err:.3f}, bound {bound}"


def test_same_seed_difference_has_no_negative_pixels(references):
    """The estimator's premise (both renders share their paths up to the second vertex)."""
    for ref in references.values():
        assert np.all(ref.mean >= 0)
