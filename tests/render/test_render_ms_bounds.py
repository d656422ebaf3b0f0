"""The multiple-scattering image against volpath on two small scenes, each at its measured model error.

The reference is :func:`mspsf.render.mitsuba_ref.multiple_reference` (volpath full minus
``max_depth = 2`` with the same seeds: exactly the paths with two or more events), fixed seeds; the
renderer on 32^3 light and diffuse grids at 32 spp, its default directions and split order (chosen
from the box's scattering optical depth and g: thin's 0.5 takes delta-Eddington at 64 directions, the
plume's order 8 at 128). The quantity is the mean relative bias of the multiple-scattering image,
``sum (x - r) / sum r``. Its expected value is the model's error in that
scene, ``MODEL_ERROR``, measured on 10 seed sets nobody chose (reference and renderer seeds drawn at
random by studies/render_bias_seeds.py: 10705, 982548, 254759, 51973, 881748, 523409, 805744, 584109,
865397, 242247), and ``SPREAD`` the standard deviation over those sets (both Monte Carlos' noise; the
references' stated errors are 1.8 % in thin and 0.8 % in dense). The test:
``|bias - MODEL_ERROR| <= 4 SPREAD`` (3 spreads, widened for the spread's own uncertainty from 10
sets; the 10 sets' largest deviation is 1.9 and 1.7 spreads). A change of the renderer that moves the
bias by more fails, in either direction. With the default:

- thin: a 200 mm box of optical depth 0.55 (HG g = 0.9) with a small point light 30 mm above it, seen
  from the side, 16x16, volpath 16 x 4096 spp: -5.6 % (spread 2.8 %, range -10.9 to -1.7 %; thin, so
  delta-Eddington at 64 directions since issue 24's thin rule, the same as before issue 24's split
  order); window +-11.2 %;
- dense: the plume at 16x16 (optical depth up to 3), volpath 16 x 1024 spp: -1.9 % (spread 1.6 %,
  range -4.6 to +0.6 %); window +-6.5 %.

(With the split's order from the cap at 128 directions, before the thin rule, thin was -2.0 %, spread
2.4 %. Before issue 24's split order dense was -0.7 %, spread 1.7 %.) Mutations of the code caught here
and in test_render_homogeneous.py: the table in docs/renderer.md ("Tests with power"). The kept
readings that the tests must reject fall far outside (thin: printed +249 %, both legs +46 %; dense:
printed -96 %, both legs -43 %, corrected -33 %).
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
    "thin": (thin_box, 4096, 16, -0.056, 0.028, ("paper", "both_legs")),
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
