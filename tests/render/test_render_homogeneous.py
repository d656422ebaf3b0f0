"""The multiple-scattering image in dense homogeneous cubes, where only the model can be wrong.

:func:`mspsf.render.scenes.homogeneous_cube` at 16x16 pixels (optical depth 2.25 with HG g = 0.8, and 5
with g = 0.85; albedo 0.99, lit by a sun at 107 degrees from the camera direction), renderer on 32^3
light and diffusion grids, 2 spp, against :func:`mspsf.render.mitsuba_ref.multiple_reference` (volpath
8 x 1024 spp, same-seed difference). Measured (this file's seed): the default (ordinates: the
delta-Eddington split, the rest by discrete ordinates) +8.7 +- 1.0 % and +8.9 +- 1.0 %; the collimated
reading (the default before: the forward part collimated, the diffuse field's first flight exact)
+10.9 % and +16.7 % (its transport approximation's isotropic share ``1 - g`` of each event puts
1.2-1.25x the light of two HG events at 107 degrees, docs/renderer.md); the collimated reading with the
forward part turned as after the light leg's Poisson number of HG events, ``angular "poisson"``, +40.8 %
and +42.0 % (that turn gives the forward part the wide angles that the diffuse field's isotropic source
already carries); the collimated reading without the first flight -2.7 % and +7.0 %; the split reading
+27.2 % and +32.2 %; the diffusive reading +17.0 % and +30.9 %. Bound +-25 % (issue 13's target): the
default inside with two standard errors to spare, the Poisson turn outside by more than two.
"""

import dataclasses

import pytest

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import multiple_reference
from mspsf.render.renderer import RenderSettings, render
from mspsf.render.scenes import homogeneous_cube
from mspsf.render.weights import MSWeight

CUBES = {"tau 2.25": (2.25, 0.8), "tau 5": (5.0, 0.85)}
BOUND = 0.25


@pytest.fixture(scope="module")
def references():
    return {name: multiple_reference(homogeneous_cube(*c, 16), 1024, 8, seed=3) for name, c in CUBES.items()}


def _bias(name: str, weight: MSWeight, ref) -> tuple[float, float]:
    settings = RenderSettings(resolution=32, diffuse_resolution=32, spp=2, ms_weight=weight, ms_skip=0.0)
    psf = render(homogeneous_cube(*CUBES[name], width=16), settings)
    m = image_metrics(psf.multiple, ref.mean, ref.stderr)
    return m["rel_bias"], m["rel_bias_err"]


@pytest.mark.parametrize("name", list(CUBES))
def test_default_is_within_the_bound(name, references):
    bias, err = _bias(name, MSWeight(), references[name])
    assert err < 0.05  # the reference resolves the bias
    assert abs(bias) + 2 * err <= BOUND, f"{name}: bias {bias:+.3f} +- {err:.3f}, bound {BOUND}"


@pytest.mark.parametrize("name", list(CUBES))
def test_poisson_turn_of_the_forward_part_falls_outside_the_bound(name, references):
    bias, err = _bias(name, dataclasses.replace(MSWeight.collimated(), angular="poisson"), references[name])
    assert abs(bias) - 2 * err > BOUND, f"{name}: bias {bias:+.3f} +- {err:.3f}, bound {BOUND}"
