"""The report's first table (mspsf.runs.claims.compact_rows): one row per claim and b, the default
estimator only, every cell text and none of them NaN (issue 23, "a first screen a reader can use")."""

from __future__ import annotations

import math
import re

from mspsf.runs.claims import compact_rows, interval_text
from mspsf.runs.validate_job import claims_sections


def test_one_row_per_claim_and_b_from_the_default_estimator(claim_rows):
    compact = compact_rows(claim_rows)
    keys = [(row["claim"], row["b [1/mm]"]) for row in compact]
    assert len(keys) == len(set(keys))
    defaults = {
        (row["claim"], f"{row['b [1/mm]']:g}") for row in claim_rows if "(default)" in row["definition"]
    }
    assert {(claim.split(" at x =")[0], b) for claim, b in keys} == {
        (claim.split(" (eq.")[0], b) for claim, b in defaults
    }
    assert len(compact) == 4 + 4 + 1 + 4  # s0 and k at four b, c_eff / c at one, the model FWHM at four
    alternative = "8.59 [-2.23, 19.41]"  # the slab row's s0: only in the full table
    assert not any(alternative in str(value) for row in compact for value in row.values())


def test_no_cell_is_nan_and_a_claim_without_value_is_one_line_saying_why(claim_rows):
    compact = compact_rows(claim_rows)
    for row in compact:
        assert all(isinstance(value, str) for value in row.values()), row
        assert not any(re.search(r"\bnan\b", value, re.IGNORECASE) for value in row.values()), row
    lines = [row for row in compact if "line" in row]
    assert [(row["claim"][:2], row["b [1/mm]"]) for row in lines] == [("s0", "0.05"), ("k ", "0.05")]
    assert all(set(row) == {"claim", "b [1/mm]", "line"} for row in lines)
    assert all("fit range [200, 174] mm is empty" in row["line"] for row in lines)


def test_each_claim_lists_its_b_in_order_and_keeps_its_verdict(claim_rows):
    compact = compact_rows(claim_rows)
    s0 = [row for row in compact if row["claim"].startswith("s0")]
    assert [row["b [1/mm]"] for row in s0] == ["0.05", "0.1", "0.2", "0.4611"]
    assert compact[: len(s0)] == s0  # each claim's rows together, not interleaved with k's
    by_key = {(r["claim"], f"{r['b [1/mm]']:g}"): r for r in claim_rows if "(default)" in r["definition"]}
    for row in compact:
        if "verdict" in row and not row["claim"].startswith("model FWHM"):
            assert row["verdict"] == by_key[(row["claim"], row["b [1/mm]"])]["verdict"]
    fwhm = [row for row in compact if row["claim"].startswith("model FWHM")]
    assert fwhm[0]["claim"] == "model FWHM at x = 60 / 120 mm"
    assert fwhm[0]["measured"] == "no value / 90.6 [89.2, 91.9]"
    assert fwhm[0]["verdict"] == "unresolved / inconsistent"


def test_the_measurement_shows_its_interval_to_two_digits_of_its_half_width():
    row = {"measured": 0.30087, "low": 0.30029, "high": 0.30145}
    assert interval_text(row) == "0.30087 [0.30029, 0.30145]"  # half-width 0.00058
    assert interval_text({"measured": -10.47, "low": -101.53, "high": 80.59}) == "-10 [-102, 81]"
    assert interval_text({"measured": 6.2, "low": math.nan, "high": math.nan}) == "6.2 (no interval)"
    assert interval_text({"measured": math.nan, "low": math.nan, "high": math.nan}) == "no value"


def test_the_report_sections_put_the_compact_table_first_and_every_row_second(claim_rows):
    compact, every = claims_sections(claim_rows)
    assert compact["columns"] == ["claim", "b [1/mm]", "paper", "measured", "verdict"]
    assert compact["rows"] == compact_rows(claim_rows)
    assert every["rows"] is claim_rows
    assert {"x [mm]", "fit from [mm]", "definition"} <= set(every["columns"])  # the union of the rows' keys
