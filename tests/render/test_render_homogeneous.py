"""The multiple-scattering image in dense homogeneous cubes, where only the model can be wrong.

:func:`mspsf.render.scenes.homogeneous_cube` at 16x16 pixels (optical depth 2.25 with HG g = 0.8, and 5
with g = 0.85; albedo 0.99, lit by a sun at 107 degrees from the camera direction), renderer on 32^3
light and diffusion grids at 32 spp, against :func:`mspsf.render.mitsuba_ref.multiple_reference`
(volpath 16 x 2048 spp, same-seed difference). The mean relative bias's expected value is the model's
error, ``MODEL_ERROR``, measured on 10 seed sets nobody chose (reference and renderer seeds drawn at
random by studies/render_bias_seeds.py, the seeds in test_render_ms_bounds.py): +8.8 % (spread 0.64 %,
range +7.9 to +9.7 %) and +7.9 % (spread 0.59 %, range +7.2 to +8.8 %); on the reference of seed 3 the
renderer's own spread over 6 seeds is 0.36 % and 0.41 %, the reference's stated error 0.5 %. The test:
``|bias - MODEL_ERROR| <= 4 SPREAD`` (3 spreads widened for the spread's uncertainty from 10 sets; the
largest of the 10 deviations is 1.5 spreads), in either direction, so that a change that moves the bias
by 2.6 % (tau 2.25) or 2.4 % (tau 5) fails. This file's seeds give +8.3 % and +7.6 % (+- 0.5 %).
Mutations of the code caught here (each applied in a throwaway run; the biases they gave): the camera
leg scored with the full ``g`` instead of ``g'`` (+2.1 %, +3.9 %), the beam's lobe at 0.75 g (+21.4 %,
+20.0 %) or toward the light (+48.6 %, +39.7 %), the diffuse field x1.15 (+22.6 %, +22.4 %), the
camera leg without the delta's share (+23.9 %, +19.2 %), the diffuse source from the unscattered light
only (-24.9 %, -46.6 %), the camera's direction reversed (tau 5: -24.4 %), the rest scattered with the
medium's g (-43.3 %, -57.2 %). The corrected reading (no diffuse light: -35.0 %, -50.4 %, +- 0.5 %) is
checked to fall outside.
"""

import pytest

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import multiple_reference
from mspsf.render.renderer import RenderSettings, render
from mspsf.render.scenes import homogeneous_cube
from mspsf.render.weights import MSWeight

CUBES = {"tau 2.25": (2.25, 0.8), "tau 5": (5.0, 0.85)}
MODEL_ERROR = {"tau 2.25": (0.088, 0.0064), "tau 5": (0.079, 0.0059)}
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
