"""Comparing two Monte Carlo references from independent seed batches (numpy/scipy only).

Bin by bin (:func:`compare_batches`), used by the agreement tests of the custom engine and the Mitsuba
light tracer (``tests/mc/test_mitsuba_agreement.py``) and the references' table of the validation
report. Each engine contributes K independent seed batches of equal size; per bin, the difference of
the batch means over its standard error from the pooled batch-to-batch variance is Student's t at
``Ka + Kb - 2`` degrees of freedom, mapped to a standard normal score z with the same tail
probability. (Under the null hypothesis the batches are exchangeable, so both groups share one
variance; for equal groups the pooled t *is* Welch's t, only its degrees of freedom differ. The
pooled form makes each relabelling's t a function of its difference of means alone, see
:func:`_permutation_exceedances`.) Two tests, each at the confidence level ``1 - alpha``:

* max |z| below the Bonferroni bound ``norm.isf(alpha / (2 n_bins))`` (family-wise false-alarm
  probability <= alpha whatever the correlation between bins);
* the chi-square summary ``sum z^2`` against its permutation distribution: if both engines simulate the
  same physics the 2K batches are exchangeable, so the statistic over all ``C(2K, K) / 2`` relabellings
  is its exact null distribution, correlated bins included; ``p_perm <= alpha`` is a disagreement
  (the smallest attainable p is ``2 / C(2K, K)``: 1.6e-4 for K = 8).

By default bins enter only when every batch of both engines scored in them and the pooled
batch-to-batch coefficient of variation is below ``max_cv`` ("enough counts"). That cut is a
selection on the data's own spread; it is sound only between two estimators of the same kind (the two
light tracers score the same collision estimators): under the null their batches are exchangeable
and the cut, computed from the pooled batches, is the same for every relabelling, so it cannot favour
either engine. Between different estimators it is biased: a camera-side render (``volpath``) is
right-skewed (rare bright paths), its high draws dominate the pooled spread, and the cut drops
exactly the bins where they fell. ``max_cv=None`` compares every bin with a non-zero variance.

Estimators whose batch values are strongly skewed per bin are compared on their totals over the bins
instead (:func:`compare_totals`): the ratio of the means of the per-batch sums with Welch's test on the
difference, the bins' samples pooled, so the per-batch total is far closer to normal than any bin.

>>> rng = np.random.default_rng(0)
>>> s = compare_batches(rng.normal(10, 1, (6, 40)), rng.normal(10, 1, (6, 40)))
>>> s["agree"]
True
>>> compare_totals(rng.normal(10, 1, (6, 40)), rng.normal(12, 1, (6, 40)))["agree"]
False
"""

from __future__ import annotations

import functools
import itertools
from typing import Any

import numpy as np
from scipy import special, stats

__all__ = ["batch_features", "compare_batches", "compare_totals"]


def batch_features(results: list[Any], tally: str) -> np.ndarray:
    """(batches, values) of one tally of a list of TankResults.

    ``tally``: ``"slice"`` (the laser-plane slice), ``"fluence"`` (scattered then uncollided laser-plane
    fluence), ``"axis"``, ``"escape"`` (the six faces then the absorbed fraction) or ``"side_view"``.
    """
    rows = []
    for r in results:
        if tally == "slice":
            rows.append(r.slice.ravel())
        elif tally == "fluence":
            rows.append(np.concatenate([r.fluence.scattered.ravel(), r.fluence.uncollided.ravel()]))
        elif tally == "axis":
            rows.append(np.asarray(r.axis))
        elif tally == "escape":
            rows.append(np.array([*r.escaped.values(), r.absorbed]))
        elif tally == "side_view":
            rows.append(r.side_view.ravel())
        else:
            raise ValueError(
                f"tally = {tally!r} is not valid; valid: 'slice', 'fluence', 'axis', 'escape', 'side_view'"
            )
    return np.array(rows, dtype=np.float64)


def _between_share(difference: np.ndarray, total_ss: np.ndarray, ka: int, kb: int) -> np.ndarray:
    """Per bin ``q = t^2 / (nu + t^2)`` of Student's t with the pooled variance, ``nu = ka + kb - 2``:
    the share of the pooled sum of squares ``total_ss`` (about the pooled mean) that lies between the
    groups, ``ka kb / (ka + kb) difference^2 / total_ss`` (``difference``: a's mean minus b's). The
    pooled sum of squares is the same for every relabelling of the batches, so q needs no group
    variances. A bin without spread (``total_ss = 0``, so no difference either) has q = 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        share = ka * kb / (ka + kb) * difference**2 / total_ss
    return np.clip(np.where(total_ss > 0, share, 0.0), 0.0, 1.0)


def _z2(q: np.ndarray, nu: int) -> np.ndarray:
    """The squared standard normal score with the same tail probability as Student's t at ``nu``
    degrees of freedom, given ``q = t^2 / (nu + t^2)`` (infinite at q = 1)."""
    with np.errstate(divide="ignore"):
        t = np.sqrt(nu * q / (1.0 - q))
    return special.ndtri(special.stdtr(nu, -t)) ** 2


def _scores(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """Per bin the signed normal score of a's mean minus b's, and the chi-square ``sum z^2``."""
    ka, kb = len(a), len(b)
    pooled = np.vstack([a, b])
    difference = a.mean(axis=0) - b.mean(axis=0)
    q = _between_share(difference, np.sum((pooled - pooled.mean(axis=0)) ** 2, axis=0), ka, kb)
    z = np.sign(difference) * np.sqrt(_z2(q, ka + kb - 2))
    return z, float(np.sum(z**2))


def _relabellings(n: int, ka: int) -> np.ndarray:
    """Every split of ``n`` batches into groups of ``ka`` and ``n - ka``, each once, as (splits, n)
    rows of 0/1 (1: the first group). Batch 0 sits in the first group; for unequal groups also in the
    second, since those splits are distinct then."""
    sizes = ((ka, 1.0),) if 2 * ka == n else ((ka, 1.0), (n - ka, 0.0))
    rows = []
    for size, first in sizes:
        for group in itertools.combinations(range(1, n), size - 1):
            row = np.full(n, 1.0 - first)
            row[[0, *group]] = first
            rows.append(row)
    return np.array(rows)


_TABLE_Q = np.linspace(0.0, 0.99, (1 << 18) + 1)
"""Nodes of ``q = t^2 / (nu + t^2)`` of the score table (q <= 0.99: |t| <= sqrt(99 nu))."""
_TABLE_STEP = _TABLE_Q[1]


@functools.lru_cache(maxsize=8)
def _score_table(nu: int) -> np.ndarray:
    """``z^2`` (:func:`_z2`) at the nodes :data:`_TABLE_Q` for ``nu`` degrees of freedom."""
    return _z2(_TABLE_Q, nu)


def _chi2_bounds(cells: np.ndarray, nu: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of each row's ``sum z^2``, given each bin's ``q`` in units of the score
    table's step (``q / _TABLE_STEP``); NaN for a row with a bin off the table. ``z^2`` grows with q,
    so the table's values at a cell's ends bound it in the cell; a relative 1e-9 is added either way
    for rounding."""
    table = _score_table(nu)
    off = ~(cells < _TABLE_Q.size - 1)
    index = np.where(off, 0, cells).astype(np.intp)
    lower = np.sum(table[index], axis=1) * (1 - 1e-9)
    upper = np.sum(table[index + 1], axis=1) * (1 + 1e-9)
    rows_off = off.any(axis=1)
    return np.where(rows_off, np.nan, lower), np.where(rows_off, np.nan, upper)


def _permutation_exceedances(
    pooled: np.ndarray, ka: int, threshold: float, block: int = 1 << 21
) -> tuple[int, int]:
    """How many relabellings of the ``pooled`` (n, bins) batches into ``ka`` and ``n - ka``
    (:func:`_relabellings`) have a chi-square ``sum z^2`` of at least ``threshold``, and how many there
    are, in array operations over blocks of ``block`` elements.

    Each relabelling's q (:func:`_between_share`) follows from its difference of means alone, one
    matrix product of the relabellings with the batches centred on the pooled mean. Each relabelling
    is first placed between bounds from a table of the scores (:func:`_chi2_bounds`); only those whose
    bounds straddle the threshold, or that leave the table, get their exact normal scores
    (:func:`_z2`), so the count is the exact statistic's."""
    n, bins = pooled.shape
    kb, nu = n - ka, n - 2
    centred = pooled - pooled.mean(axis=0)
    total, total_ss = centred.sum(axis=0), np.sum(centred**2, axis=0)
    # q = ka kb / n d^2 / total_ss with d = (1/ka + 1/kb) sum_a - total / kb: in table steps, per bin
    with np.errstate(divide="ignore"):
        to_cells = np.where(total_ss > 0, ka * kb / n / total_ss / _TABLE_STEP, 0.0)
    masks = _relabellings(n, ka)
    count = 0
    step = max(1, block // max(bins, 1))
    for start in range(0, len(masks), step):
        difference = (masks[start : start + step] @ centred) * (1.0 / ka + 1.0 / kb) - total / kb
        with np.errstate(invalid="ignore"):
            cells = difference * difference * to_cells
        lower, upper = _chi2_bounds(cells, nu)
        count += int(np.sum(lower >= threshold))
        exact = ~(lower >= threshold) & ~(upper < threshold)
        if np.any(exact):
            q = _between_share(difference[exact], total_ss, ka, kb)
            count += int(np.sum(np.sum(_z2(q, nu), axis=1) >= threshold))
    return count, len(masks)


def _check_batches(a: Any, b: Any) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1] or min(len(a), len(b)) < 3:
        raise ValueError(f"batches of shapes {a.shape} and {b.shape} are not valid; need (K >= 3, bins) each")
    return a, b


def compare_batches(
    a: np.ndarray, b: np.ndarray, alpha: float = 1e-3, max_cv: float | None = 0.5
) -> dict[str, Any]:
    """Compare per-batch tallies ``a`` (Ka, bins) and ``b`` (Kb, bins), Ka, Kb >= 3.

    ``max_cv``: the cut on the pooled coefficient of variation (bins scored in every batch with a CV
    below it); None: no cut, every bin whose batches vary enters (see the module's note on when the cut
    is sound). Returns a dict: ``bins`` (used), ``chi2_dof`` (sum z^2 / bins), ``max_abs_z``,
    ``z_bound`` (Bonferroni), ``p_perm`` (permutation p-value of the chi-square), ``agree`` (both tests
    pass at ``1 - alpha``) and the pooled means ``mean_a``, ``mean_b`` of the bins used.
    """
    a, b = _check_batches(a, b)
    pooled = np.vstack([a, b])
    spread = pooled.std(axis=0, ddof=1) > 1e-12 * np.abs(pooled).max(axis=0)  # not one value throughout
    if max_cv is None:
        keep = spread & ((a.var(axis=0, ddof=1) + b.var(axis=0, ddof=1)) > 0)
    else:
        with np.errstate(invalid="ignore", divide="ignore"):
            cv = pooled.std(axis=0, ddof=1) / pooled.mean(axis=0)
        keep = np.all(pooled > 0, axis=0) & (cv < max_cv) & spread
    if not np.any(keep):
        raise ValueError("no bin has enough counts in every batch; use more photons or larger bins")
    a, b, pooled = a[:, keep], b[:, keep], pooled[:, keep]
    z, chi2 = _scores(a, b)
    threshold = chi2 * (1 - 1e-9)
    exceeding, relabellings = _permutation_exceedances(pooled, len(a), threshold)
    p_perm = exceeding / relabellings
    bound = float(stats.norm.isf(alpha / (2 * z.size)))
    max_z = float(np.abs(z).max())
    return {
        "bins": int(z.size),
        "chi2_dof": chi2 / z.size,
        "max_abs_z": max_z,
        "z_bound": bound,
        "p_perm": p_perm,
        "agree": bool(max_z < bound and p_perm > alpha),
        "mean_a": a.mean(axis=0),
        "mean_b": b.mean(axis=0),
    }


def compare_totals(a: np.ndarray, b: np.ndarray, alpha: float = 1e-3, level: float = 0.95) -> dict[str, Any]:
    """Compare the totals over all bins of per-batch tallies ``a`` (Ka, bins) and ``b`` (Kb, bins).

    Per batch the bins are summed (no bin is selected); Welch's t of the difference of the mean totals
    (:func:`scipy.stats.ttest_ind`, unequal variances) is the test: ``agree`` when its two-sided p
    exceeds ``alpha``. Returns ``bins``, ``ratio`` (mean total of ``a`` over that of ``b``),
    ``ratio_low``, ``ratio_high`` (its ``level`` interval, delta method with Welch's degrees of
    freedom), ``z`` (the normal score of the same tail probability, signed like a - b), ``dof``,
    ``p`` and ``agree``.
    """
    a, b = _check_batches(a, b)
    ta, tb = a.sum(axis=1), b.sum(axis=1)
    ma, mb = ta.mean(), tb.mean()
    if not mb > 0:
        raise ValueError(f"the mean total of b = {mb!r} is not valid; valid: > 0 (a ratio to it is taken)")
    if not ta.var() + tb.var() > 0:
        raise ValueError("the totals do not vary from batch to batch; there is no variance to test against")
    test = stats.ttest_ind(ta, tb, equal_var=False)
    ratio = float(ma / mb)
    ratio_se = np.sqrt(ta.var(ddof=1) / len(ta) + ratio**2 * tb.var(ddof=1) / len(tb)) / mb
    half = float(stats.t.isf((1 - level) / 2, test.df) * ratio_se)
    p = float(test.pvalue)
    return {
        "bins": int(a.shape[1]),
        "ratio": ratio,
        "ratio_low": ratio - half,
        "ratio_high": ratio + half,
        "z": float(np.sign(test.statistic) * stats.norm.isf(p / 2)),
        "dof": float(test.df),
        "p": p,
        "agree": bool(p > alpha),
    }
