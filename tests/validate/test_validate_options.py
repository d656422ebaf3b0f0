"""SlabOptions: bad settings refused when the object is made, and the validation's own settings."""

import dataclasses

import pytest

from mspsf.runs.validation import ValidationConfig
from mspsf.validate import SlabOptions


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"level": 1.0}, "level = 1.0 is outside"),
        ({"level": 0.0}, "level = 0.0 is outside"),
        ({"relative_error_floor": -0.1}, "relative_error_floor = -0.1 is negative"),
        ({"weights": "poisson"}, "weights = 'poisson' is not valid"),
        ({"window": -1.0}, "window = -1.0 mm is not valid"),
    ],
)
def test_bad_settings_are_refused_when_made(settings, match):
    with pytest.raises(ValueError, match=match):
        SlabOptions(**settings)


def test_the_validation_carries_its_error_floor_and_an_unweighted_c_eff_fit():
    """The run's one object: its s0/k model error from the config, the c_eff fit unweighted (as
    docs/validation.md item 4 says), every other setting the defaults."""
    config = ValidationConfig(fwhm_error_floor=0.05)
    options = config.slab_options()
    assert options.relative_error_floor == 0.05 and options.attenuation_weighted is False
    assert dataclasses.replace(options, relative_error_floor=0.03, attenuation_weighted=True) == SlabOptions()
