"""The paper's claims and their verdicts (mspsf.runs.claims).

The paper's values are typed here from the paper itself, not read from the code under test: the onset
shift of 8 mean free paths (section 3.3 and Fig. 4: the model is evaluated at S - 8/b), the factor 2/3
on eq. 1's variance (section 3.2, from Tessendorf's path integral), and the effective attenuation of
about 0.45 c for the densest medium, c = 0.4614 /mm (section 3.3, Fig. 5).
"""

import math

import pytest

from mspsf.model.paper_values import PAPER_VALUES
from mspsf.runs.claims import CLAIM_RESOLUTION, verdict
from mspsf.validate import Estimate

PAPER_S0 = 8.0
PAPER_K = 2.0 / 3.0
PAPER_C_EFF_OVER_C = 0.45


def test_the_code_holds_the_papers_values():
    assert PAPER_VALUES["s0"] == PAPER_S0
    assert PAPER_VALUES["k"] == pytest.approx(PAPER_K, rel=1e-12)
    assert PAPER_VALUES["c_eff_over_c"] == PAPER_C_EFF_OVER_C


def test_a_claim_inside_the_interval_is_consistent_and_just_outside_is_not():
    k = PAPER_K
    assert verdict(Estimate(0.70, k - 1e-6, 0.72), k) == "consistent"
    assert verdict(Estimate(0.70, k + 1e-6, 0.72), k) == "inconsistent"
    assert verdict(Estimate(0.60, 0.55, k - 1e-6), k) == "inconsistent"


def test_no_value_or_no_interval_is_unresolved_with_its_reason():
    assert verdict(Estimate.failed("fit range is empty"), 8.0) == "unresolved: fit range is empty"
    assert verdict(Estimate(8.0), 8.0).startswith("unresolved: no interval")
    assert verdict(Estimate(8.0, math.nan, math.nan, reason=""), 8.0).startswith("unresolved")


def test_an_interval_wider_than_the_rule_is_unresolved_not_consistent():
    """The issue's cases: the slab estimator with a 2 degree filter gave k = 0.0003 [-183.6, 183.6] and
    s0 = -10.5 [-101.5, 80.6], both called consistent."""
    assert verdict(Estimate(0.0003, -183.6, 183.6), PAPER_K).startswith("unresolved: interval +-1.8e+02")
    assert verdict(Estimate(-10.5, -101.5, 80.6), PAPER_S0).startswith("unresolved: interval +-91")
    half = CLAIM_RESOLUTION * PAPER_S0
    assert verdict(Estimate(8.0, 8.0 - half * 0.999, 8.0 + half * 0.999), PAPER_S0) == "consistent"
    assert verdict(Estimate(8.0, 8.0 - half * 1.001, 8.0 + half * 1.001), PAPER_S0).startswith("unresolved")


def test_a_zero_claim_is_judged_on_the_measured_value():
    """Before the 8/b onset the model's FWHM is 0: the measurement decides when it is resolved."""
    assert verdict(Estimate(1.46, 1.45, 1.47), 0.0) == "inconsistent"
    assert verdict(Estimate(1.46, 0.2, 2.7), 0.0).startswith("unresolved")
