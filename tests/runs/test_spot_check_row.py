"""The report row of the volpath spot check (:func:`mspsf.runs.engine_crosscheck.totals_agreement_row`) on
synthetic batches: the columns of the engines' rows, the verdict of Welch's test on the totals at
99.9 %, and a comparison that cannot be made reported as a row that does not agree."""

from __future__ import annotations

import math

import numpy as np

from mspsf.runs.engine_crosscheck import agreement_row, totals_agreement_row


def test_totals_row_has_the_engine_rows_columns_and_its_verdict():
    rng = np.random.default_rng(3)
    same = totals_agreement_row(0.05, "strip", rng.normal(1, 0.2, (16, 30)), rng.normal(1, 0.2, (8, 30)))
    low = totals_agreement_row(0.05, "strip", rng.normal(0.8, 0.2, (16, 30)), rng.normal(1, 0.2, (8, 30)))
    engines = agreement_row(0.05, "strip", rng.normal(1, 0.2, (8, 30)), rng.normal(1, 0.2, (8, 30)))
    assert set(engines) <= set(same)
    assert same["agree"] and same["bins"] == 30 and same["ratio low"] < 1 < same["ratio high"]
    assert math.isnan(same["permutation p"]) and math.isclose(same["max |z|"], abs(same["z"]))
    assert not low["agree"] and low["z"] < -same["bound"] and 0.75 < low["ratio"] < 0.85
    assert "ratio of the totals" in low["note"]


def test_totals_row_reports_what_cannot_be_compared():
    row = totals_agreement_row(0.05, "strip", np.ones((4, 3)), np.zeros((4, 3)), note="4 renders")
    assert not row["agree"] and row["note"].startswith("4 renders: ") and "mean total of b" in row["note"]
