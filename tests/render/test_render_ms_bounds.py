"""The multiple-scattering image against volpath on two small scenes, each at its measured model error.

The reference is :func:`mspsf.render.mitsuba_ref.multiple_reference` (volpath full minus
``max_depth = 2`` with the same seeds: exactly the paths with two or more events), fixed seeds; the
renderer on 32^3 light and diffuse grids at 32 spp, its default directions (128) and split order. The
quantity is the mean relative bias of the multiple-scattering image, ``sum (x - r) / sum r``. Its
expected value is the model's error in that
scene, ``MODEL_ERROR``, measured on 10 seed sets nobody chose (reference and renderer seeds drawn at
random by studies/render_bias_seeds.py: 10705, 982548, 254759, 51973, 881748, 523409, 805744, 584109,
865397, 242247), and ``SPREAD`` the standard deviation over those sets (both Monte Carlos' noise; the
references' stated errors are 1.8 % in thin and 0.8 % in dense). The test:
``|bias - MODEL_ERROR| <= 4 SPREAD`` (3 spreads, widened for the spread's own uncertainty from 10
sets; the 10 sets' largest deviation is 2.0 and 1.7 spreads). A change of the renderer that moves the
bias by more fails, in either direction. With the default (128 directions, the split's order from the
medium: 5 for thin's g 0.9, 8 for the plume's 0.7):

- thin: a 200 mm box of optical depth 0.55 (HG g = 0.9) with a small point light 30 mm above it, seen
  from the side, 16x16, volpath 16 x 4096 spp: -2.0 % (spread 2.4 %, range -6.9 to +1.2 %);
  window +-9.7 %;
- dense: the plume at 16x16 (optical depth up to 3), volpath 16 x 1024 spp: -1.9 % (spread 1.6 %,
  range -4.6 to +0.6 %); window +-6.5 %.

(Before issue 24's split order, delta-Eddington at 64 directions: thin -5.6 %, spread 2.8 %; dense
-0.7 %, spread 1.7 %.) This file's seeds give thin -0.6 +- 1.7 %, dense +1.1 +- 0.8 %. Mutations of
the code caught here (each applied in a throwaway run by patching one function; the bias they gave
with this file's seeds, thin / dense): the diffuse light x1.15 (+8.4 / +16.0 %), the beam's emission
lobe at 0.75 g (+15.8 / +25.1 %) or toward the light (-20.3 / +40.7 %), the camera leg without the
delta's share (thin +9.0 %), the camera's direction reversed (-40.1 / +32.6 %), the rest scattered with
the medium's g instead of g' (thin -16.1 %). Inside here, caught by test_render_homogeneous.py (and the
first by test_render_ordinates.py): the camera leg scored with the full g (-5.6 / -1.3 %) and the
split's order forced to 2 (-5.2 / +1.4 %). The kept readings that the tests must reject fall far
outside (thin: printed +249 %, both legs +46 %; dense: printed -96 %, both legs -43 %, corrected
-33 %).
"""

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import multiple_reference
from mspsf.render.renderer import RenderSettings, render
from mspsf.render.scene import RenderScene
from mspsf.render.scenes import build_scene, thin_box
from mspsf.render.weights import MSWeight


def _dense() -> RenderScene:
    return build_scene("plume", 16, 16, 16)


SPP = 32
CASES = {  # scene, volpath spp per batch, batches, MODEL_ERROR, SPREAD, readings to reject
    "thin": (thin_box, 4096, 16, -0.020, 0.024, ("paper", "both_legs")),
    "dense": (_dense, 1024, 16, -0.019, 0.016, ("paper", "both_legs", "corrected")),
}  # fmt: skip


@pytest.fixture(scope="module")
def references():
    return {name: multiple_reference(make(), spp, n, seed=3) for name, (make, spp, n, *_) in CASES.items()}


def _bias(scene: RenderScene, weight: MSWeight, ref) -> tuple[float, float]:
    psf = render(scene, RenderSettings(resolution=32, spp=SPP, ms_weight=weight, ms_skip=0.0))
    m = image_metrics(psf.multiple, ref.mean, ref.stderr)
    return m["rel_bias"], m["rel_bias_err"]


@pytest.mark.parametrize("case", list(CASES))
def test_default_multiple_scattering_is_at_its_measured_model_error(case, references):
    make, _, _, model_error, spread, _ = CASES[case]
    bias, err = _bias(make(), MSWeight(), references[case])
    assert err < spread  # the reference's own noise is below the measured spread
    assert abs(bias - model_error) <= 4 * spread, (
        f"{case}: bias {bias:+.3f} +- {err:.3f}; measured model error {model_error:+.3f}, spread {spread}"
    )


@pytest.mark.parametrize("case, reading", [(c, r) for c, (*_, rejected) in CASES.items() for r in rejected])
def test_rejected_readings_fall_outside_the_window(case, reading, references):
    make, _, _, model_error, spread, _ = CASES[case]
    name, *source = reading.split()  # "name" or "name source"
    bias, err = _bias(make(), getattr(MSWeight, name)(*source), references[case])
    assert abs(bias - model_error) > 4 * spread, f"{case} {reading}: bias {bias:+.3f} +- {err:.3f}"


def test_same_seed_difference_has_no_negative_pixels(references):
    """The estimator's premise (both renders share their paths up to the second vertex)."""
    for ref in references.values():
        assert np.all(ref.mean >= 0)
