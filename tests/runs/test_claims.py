"""The verdict of a claim against a measured interval (mspsf.runs.claims.verdict)."""

import math

from mspsf.runs.claims import PAPER_CLAIMS, verdict
from mspsf.validate import Estimate


def test_a_claim_inside_the_interval_is_consistent_and_just_outside_is_not():
    k = PAPER_CLAIMS["k"]
    assert verdict(Estimate(0.70, k - 1e-6, 0.72), k) == "consistent"
    assert verdict(Estimate(0.70, k + 1e-6, 0.72), k) == "inconsistent"
    assert verdict(Estimate(0.60, 0.55, k - 1e-6), k) == "inconsistent"


def test_no_value_or_no_interval_is_unresolved_with_its_reason():
    assert verdict(Estimate.failed("fit range is empty"), 8.0) == "unresolved: fit range is empty"
    assert verdict(Estimate(8.0), 8.0).startswith("unresolved: no interval")
    assert verdict(Estimate(8.0, math.nan, math.nan, reason=""), 8.0).startswith("unresolved")
