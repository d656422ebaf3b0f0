"""Comparisons without selection on the data's own spread (:mod:`mspsf.mc.mitsuba_compare`), on synthetic
batches whose law is known (numpy only, fixed seeds).

The skewed batches imitate a camera-side render: per bin the mean of ``N`` samples that are mostly
small with a rare large value (probability 1/500, weight 500x the rest), so the per-bin batch mean is
right-skewed while its expectation equals that of a normal-batch engine. Confidence levels are stated
per test.
"""

from __future__ import annotations

import numpy as np
import pytest

from mspsf.mc.mitsuba_compare import compare_batches, compare_totals

BINS = 30
N = 500  # samples per bin and batch: about 1 rare value per bin, a per-bin CV about 0.5
RARE, WEIGHT = 1 / 500, 500.0


def _skewed(rng: np.random.Generator, k: int, scale: float = 1.0) -> np.ndarray:
    """(k, BINS) batch means, expectation ``scale``: means of N samples, c or (with RARE) WEIGHT c."""
    c = 1.0 / (1 - RARE + RARE * WEIGHT)
    hits = rng.binomial(N, RARE, size=(k, BINS))
    return scale * c * ((N - hits) + WEIGHT * hits) / N


def _normal(rng: np.random.Generator, k: int) -> np.ndarray:
    """(k, BINS) normal batch means, expectation 1, CV 0.3 (a light tracer's pixels in the spot check)."""
    return rng.normal(1.0, 0.3, size=(k, BINS))


def cv_cut_ratios(seed: int) -> tuple[float, float]:
    """(mean kept-bin ratio, mean totals' ratio) of 4 skewed against 4 normal batches over 100 repeats,
    the pooled CV cut at 0.5."""
    rng = np.random.default_rng(seed)
    kept, total = [], []
    for _ in range(100):
        a, b = _skewed(rng, 4), _normal(rng, 4)
        s = compare_batches(a, b, max_cv=0.5)
        kept.append(s["mean_a"].sum() / s["mean_b"].sum())
        total.append(compare_totals(a, b)["ratio"])
    return float(np.mean(kept)), float(np.mean(total))


def test_cv_cut_selects_against_skewed_batches_and_totals_do_not():
    """The mechanism of the volpath spot check's old bias: 4 skewed against 4 normal batches, the pooled
    CV cut keeps the bins without a rare large value, so the kept bins' ratio is low; the totals' is not.
    Over 100 repeats (standard error of either mean ratio about 0.005): the kept-bin ratio's mean is
    below 0.985, the totals' within 0.015 of 1 (3 standard errors). Measured at the test's seed and
    five random ones (254417404, 470484821, 512141660, 954890392, 901853524;
    ``studies/compare_totals_seeds.py``): kept-bin ratio 0.959-0.974, totals' ratio 0.995-1.006."""
    kept, total = cv_cut_ratios(12)
    assert kept < 0.985
    assert abs(total - 1) < 0.015


def false_alarms_and_found(seed: int) -> tuple[int, int]:
    """Of 400 repeats of 16 skewed against 8 normal batches at alpha = 0.05: (how many the totals'
    comparison calls different, how many it calls different when the skewed ones are 15 % low)."""
    rng = np.random.default_rng(seed)
    false_alarms = sum(
        not compare_totals(_skewed(rng, 16), _normal(rng, 8), alpha=0.05)["agree"] for _ in range(400)
    )
    found = sum(
        not compare_totals(_skewed(rng, 16, scale=0.85), _normal(rng, 8), alpha=0.05)["agree"]
        for _ in range(400)
    )
    return false_alarms, found


def test_compare_totals_false_alarms_and_power_on_skewed_batches():
    """16 skewed batches against 8 normal ones, 400 repeats: at alpha = 0.05 the false-alarm count is
    within the 99.9 % binomial range of 5 % (7 to 35 of 400); a 15 % scale error is found in more than
    90 % of the repeats. Measured at the tests' seeds and the same five random ones: false alarms 12-30,
    found 399-400."""
    false_alarms, found = false_alarms_and_found(13)
    assert 7 <= false_alarms <= 35
    assert found > 360


def test_compare_totals_interval_and_verdict():
    rng = np.random.default_rng(14)
    a, b = rng.normal(1.2, 0.01, (10, 5)), rng.normal(1.0, 0.01, (8, 5))
    s = compare_totals(a, b)
    assert not s["agree"] and s["z"] > 0 and s["bins"] == 5
    assert s["ratio_low"] < 1.2 < s["ratio_high"] and s["ratio_high"] - s["ratio_low"] < 0.02


def test_no_cut_keeps_every_varying_bin():
    rng = np.random.default_rng(15)
    a, b = _skewed(rng, 4), _normal(rng, 8)
    a[:, 0] = b[:, 0] = 0.0  # a bin without information in either engine
    assert compare_batches(a, b, max_cv=None)["bins"] == BINS - 1
    assert compare_batches(a, b, max_cv=0.5)["bins"] < BINS - 1


def test_compare_totals_rejects_bad_input():
    with pytest.raises(ValueError, match="shapes"):
        compare_totals(np.ones((2, 3)), np.ones((4, 3)))
    with pytest.raises(ValueError, match="mean total of b"):
        compare_totals(np.ones((4, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="do not vary"):
        compare_totals(np.ones((4, 3)), np.ones((4, 3)))
