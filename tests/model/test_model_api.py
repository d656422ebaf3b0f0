"""The public API: documented with runnable examples and equation references, free of Dr.Jit."""

from __future__ import annotations

import subprocess
import sys

import pytest

from mspsf import model

FUNCTIONS = [name for name in model.__all__ if callable(getattr(model, name))]


@pytest.mark.parametrize("name", FUNCTIONS)
def test_documented_with_example(name: str) -> None:
    doc = getattr(model, name).__doc__ or ""
    assert ">>>" in doc, f"{name} has no runnable example"


@pytest.mark.parametrize(
    ("name", "reference"),
    [
        ("mean_square_angle", "eq. 2"),
        ("spread_variance", "eq. 1"),
        ("spread_variance_coefficients", "eq. 1"),
        ("spread_variance_optical", "eq. 18"),
        ("spread_variance_optical_coefficients", "eq. 18"),
        ("spread_fwhm", "section 3.3"),
        ("paper_long_limit", "eq. 1"),
        ("beer_lambert", "Fig. 5"),
        ("diffusion_attenuation", "Fig. 5"),
    ],
)
def test_equation_referenced(name: str, reference: str) -> None:
    assert reference.lower() in getattr(model, name).__doc__.lower()


def test_mean_square_angle_says_which_estimate() -> None:
    assert "2 (1 - g)" in model.mean_square_angle.__doc__


def test_does_not_import_drjit() -> None:
    code = "import sys, mspsf.model; sys.exit('drjit' in sys.modules or 'mitsuba' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
