"""The engine cross-check's permutation test (:func:`mspsf.mc.mitsuba_compare.compare_batches`) against
an independent exact computation: scipy's ``permutation_test`` over every split of the pooled batches,
with each bin's score from scipy's two-sample t test with the pooled variance (``ttest_ind``)."""

import numpy as np
import pytest
from scipy import stats

from mspsf.mc import mitsuba_compare as mc
from mspsf.mc.mitsuba_compare import _score_table, compare_batches


def _chi2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """sum over bins (last axis) of z^2, z the normal score of the pooled t test's one-sided p (batches
    on the second last axis)."""
    p = stats.ttest_ind(a, b, alternative="greater", axis=-2).pvalue
    return np.sum(stats.norm.isf(p) ** 2, axis=-1)


def _scipy_p(a: np.ndarray, b: np.ndarray) -> float:
    """scipy's exact permutation p-value of the chi-square, relabelling the batches' indices."""
    pooled = np.vstack([a, b])
    result = stats.permutation_test(
        (np.arange(len(a)), np.arange(len(a), len(pooled))),
        lambda i, j, axis: _chi2(pooled[i], pooled[j]),
        permutation_type="independent",
        vectorized=True,
        n_resamples=np.inf,
        alternative="greater",
    )
    return float(result.pvalue)


@pytest.mark.parametrize(
    ("ka", "kb", "shift", "bins"),
    [(6, 6, 0.0, 25), (5, 7, 0.0, 25), (6, 6, 0.8, 25), (7, 4, 0.5, 25), (8, 8, 0.05, 300)],
)
def test_permutation_p_equals_scipys_exact_permutation_test(ka, kb, shift, bins):
    """Equal and unequal groups, with and without a real difference, and 300 bins, where nearly every
    relabelling is decided by the score table's bounds: the same p-value (to rounding: scipy counts a
    relabelling as reaching the observed value within a relative 1e-14, ours 1e-9)."""
    rng = np.random.default_rng(ka * 100 + kb + int(10 * shift))
    a = rng.gamma(4.0, 1.0, (ka, bins)) + shift
    b = rng.gamma(4.0, 1.0, (kb, bins))
    ours = compare_batches(a, b, max_cv=None)["p_perm"]
    assert ours == pytest.approx(_scipy_p(a, b), rel=1e-12, abs=1e-12)


def test_permutation_p_tells_a_shift_from_noise():
    """8 + 8 batches of 40 bins: a 10 % shift of every bin gives the smallest attainable p, 1 / 6435;
    the same batches unshifted a p far from it."""
    rng = np.random.default_rng(7)
    a, b = rng.normal(10.0, 1.0, (8, 40)), rng.normal(10.0, 1.0, (8, 40))
    assert compare_batches(a, b)["p_perm"] > 0.01
    assert compare_batches(a * 1.1, b)["p_perm"] == pytest.approx(1 / 6435)


@pytest.mark.parametrize("nu", [14, 10])
def test_score_table_grows_with_q(nu):
    """The bounds' premise: z^2 grows with q = t^2 / (nu + t^2) on the table."""
    assert np.all(np.diff(_score_table(nu)) > 0)


def test_a_bin_with_the_same_value_in_every_batch_is_left_out():
    """Both engines scoring exactly 0.1 in one bin agree there: the bin has no spread to test against
    (it made the chi-square NaN and the permutation p 0, a disagreement)."""
    rng = np.random.default_rng(5)
    a, b = rng.normal(10.0, 1.0, (8, 40)), rng.normal(10.0, 1.0, (8, 40))
    a[:, 3] = b[:, 3] = 0.1
    result = compare_batches(a, b)
    assert result["bins"] == 39 and np.isfinite(result["chi2_dof"]) and result["agree"]
    assert compare_batches(a * 1.1, b)["p_perm"] == pytest.approx(1 / 6435)


def test_relabellings_off_the_score_table_are_counted_exactly():
    """Within-group spreads 100x below the shift put many relabelling-bins beyond the score table
    (q > 0.99): the count equals a brute-force count with the exact scores of every relabelling."""
    rng = np.random.default_rng(11)
    a, b = rng.normal(10.0, 0.01, (6, 25)), rng.normal(10.0, 0.01, (6, 25))
    a[:, :5] += 1.0  # five bins far apart, the rest agreeing
    pooled = np.vstack([a, b])
    centred = pooled - pooled.mean(axis=0)
    total_ss = np.sum(centred**2, axis=0)
    masks = mc._relabellings(12, 6)
    differences = (masks @ centred) / 6 - ((1 - masks) @ centred) / 6
    q = mc._between_share(differences, total_ss, 6, 6)
    assert np.count_nonzero(q > mc._TABLE_Q[-1]) >= 5  # the off-table path is exercised
    chi2 = mc._scores(a, b)[1]
    brute = int(np.sum(np.sum(mc._z2(q, 10), axis=1) >= chi2 * (1 - 1e-9)))
    assert mc._permutation_exceedances(pooled, 6, chi2 * (1 - 1e-9)) == (brute, len(masks))
