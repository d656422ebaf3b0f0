"""The multiple-scattering image in dense homogeneous cubes, where only the model can be wrong.

:func:`mspsf.render.scenes.homogeneous_cube` at 16x16 pixels (optical depth 2.25 with HG g = 0.8, and 5
with g = 0.85; albedo 0.99, lit by a sun at 107 degrees from the camera direction), renderer on 32^3
light and diffuse grids at 32 spp, against :func:`mspsf.render.mitsuba_ref.multiple_reference`
(volpath 16 x 2048 spp, same-seed difference), the renderer's default directions (128) and split
order (8 for g 0.8, 6 for g 0.85). The mean relative bias's expected value is the model's error,
``MODEL_ERROR``, measured on 10 seed sets nobody chose (reference and renderer seeds drawn at random by
studies/render_bias_seeds.py, the seeds in test_render_ms_bounds.py): +0.6 % (spread 0.61 %, range
-0.4 to +1.3 %) and +1.5 % (spread 0.55 %, range +0.9 to +2.4 %); the references' stated error 0.5 %.
(Before issue 24's split order, delta-Eddington at 64 directions: +8.8 % and +7.9 %.) The test:
``|bias - MODEL_ERROR| <= 4 SPREAD`` (3 spreads widened for the spread's uncertainty from 10 sets; the
largest of the 10 deviations is 1.6 spreads), in either direction, so that a change that moves the bias
by 2.4 % (tau 2.25) or 2.2 % (tau 5) fails. This file's seeds give +0.1 % and +1.2 % (+- 0.5 %).
Mutations of the code caught here (each applied in a throwaway run by patching one function; the biases
they gave): the camera leg scored with the full ``g`` instead of ``g'`` (-4.6 %, -4.5 %), the beam's
lobe at 0.75 g (+35.5 %, +29.4 %) or toward the light (+38.6 %, +14.1 %), the diffuse light x1.15
(+14.7 %, +15.9 %), the camera leg without the delta's share (+5.1 %, +9.5 %), the camera's direction
reversed (+33.6 %, -12.9 %), the rest scattered with the medium's g (-14.5 %, -37.5 %), the split's
order forced to 2, delta-Eddington (+7.9 %, +7.4 %). The corrected reading (no diffuse light: -35.0 %,
-50.4 %, +- 0.5 %) is checked to fall outside.
"""

import pytest

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import multiple_reference
from mspsf.render.renderer import RenderSettings, render
from mspsf.render.scenes import homogeneous_cube
from mspsf.render.weights import MSWeight

CUBES = {"tau 2.25": (2.25, 0.8), "tau 5": (5.0, 0.85)}
MODEL_ERROR = {"tau 2.25": (0.0058, 0.0061), "tau 5": (0.0151, 0.0055)}
"""Per cube: the measured mean bias and its spread over 10 seed sets (see the module docstring)."""
SPP = 32


@pytest.fixture(scope="module")
def references():
    return {name: multiple_reference(homogeneous_cube(*c, 16), 2048, 16, seed=3) for name, c in CUBES.items()}


def _bias(name: str, weight: MSWeight, ref) -> tuple[float, float]:
    settings = RenderSettings(resolution=32, diffuse_resolution=32, spp=SPP, ms_weight=weight, ms_skip=0.0)
    psf = render(homogeneous_cube(*CUBES[name], width=16), settings)
    m = image_metrics(psf.multiple, ref.mean, ref.stderr)
    return m["rel_bias"], m["rel_bias_err"]


@pytest.mark.parametrize("name", list(CUBES))
def test_default_is_at_its_measured_model_error(name, references):
    model_error, spread = MODEL_ERROR[name]
    bias, err = _bias(name, MSWeight(), references[name])
    assert err < spread  # the reference's own noise is below the measured spread
    assert abs(bias - model_error) <= 4 * spread, (
        f"{name}: bias {bias:+.3f} +- {err:.3f}; measured model error {model_error:+.3f}, spread {spread}"
    )


@pytest.mark.parametrize("name", list(CUBES))
def test_the_corrected_reading_falls_outside_the_window(name, references):
    model_error, spread = MODEL_ERROR[name]
    bias, err = _bias(name, MSWeight.corrected(), references[name])
    assert abs(bias - model_error) > 4 * spread, f"{name}: bias {bias:+.3f} +- {err:.3f}"
