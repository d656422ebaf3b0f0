"""The one jackknife table every width estimator goes through (``validate.jackknife.jackknife_table``),
against the delete-one jackknife written out by hand on random batches."""

import math

import numpy as np
import pytest
from scipy import stats

from mspsf.validate.estimate import Estimate
from mspsf.validate.jackknife import jackknife_table


def _by_hand(batches: np.ndarray, statistic, level: float = 0.95) -> tuple[float, float, float]:
    """Value, standard error and half-width of the delete-one jackknife of ``statistic`` (one row)."""
    n = batches.shape[0]
    value = statistic(batches.mean(axis=0))
    theta = np.array([statistic(np.delete(batches, i, axis=0).mean(axis=0)) for i in range(n)])
    se = math.sqrt((n - 1) / n * np.sum((theta - theta.mean()) ** 2))
    return value, se, stats.t.ppf(0.5 + level / 2, n - 1) * se


def _peak_ratio(profile: np.ndarray) -> float:
    """A nonlinear statistic: the peak over the mean."""
    return float(profile.max() / profile.mean())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_each_row_is_the_delete_one_jackknife_of_its_statistic(seed):
    """Every row and statistic equals the hand-written jackknife (value, standard error, interval at
    two levels); a table whose replicates were the full mean, or left out the wrong batch, gives other
    standard errors and fails."""
    batches = np.random.default_rng(seed).gamma(2.0, 1.0, size=(7, 3, 11))
    for level in (0.95, 0.68):
        table = jackknife_table(batches, {"ratio": _peak_ratio, "sum": lambda p: float(p.sum())}, level=level)
        for name, statistic in (("ratio", _peak_ratio), ("sum", lambda p: float(p.sum()))):
            for row in range(3):
                value, se, half = _by_hand(batches[:, row], statistic, level)
                estimate = table[name].estimates[row]
                assert estimate.value == pytest.approx(value, rel=1e-12)
                assert estimate.stderr == pytest.approx(se, rel=1e-10)
                assert estimate.high - estimate.value == pytest.approx(half, rel=1e-10)
                assert estimate.level == level and estimate.method == "jackknife-t"
        assert table["ratio"].replicates.shape == (7, 3)


def test_a_tuple_key_fills_each_named_column_from_one_evaluation():
    """A statistic returning two estimates under ``("a", "b")`` gives the same columns as the two
    apart, and is evaluated once per profile (the Gaussian core's sigma and missed fraction)."""
    batches = np.random.default_rng(5).normal(1.0, 0.1, size=(4, 2, 6))
    calls = []

    def both(p):
        calls.append(1)
        return Estimate(float(p[0])), Estimate(float(p[-1] ** 2))

    table = jackknife_table(batches, {("a", "b"): both})
    apart = jackknife_table(batches, {"a": lambda p: float(p[0]), "b": lambda p: float(p[-1] ** 2)})
    for name in ("a", "b"):
        assert table[name].values.tolist() == apart[name].values.tolist()
        assert table[name].stderr.tolist() == apart[name].stderr.tolist()
    assert len(calls) == 2 * (1 + 4)  # rows x (central + one per batch)


def test_what_has_no_interval_says_why():
    """A NaN central value keeps its reason; a NaN replicate leaves the value without an interval and
    counts them; one batch says so; ``replicates=False`` gives values only; a note stays."""
    batches = np.random.default_rng(7).normal(1.0, 0.1, size=(5, 1, 4))

    def failing(p):
        return Estimate.failed("no crossing")

    def noted(p):
        return Estimate(float(p.sum()), note="a note")

    table = jackknife_table(batches, {"failing": failing, "noted": noted})
    assert table["failing"].estimates[0].reason == "no crossing"
    assert table["noted"].estimates[0].note == "a note" and table["noted"].estimates[0].has_interval

    first = float(batches.mean(axis=0)[0, 0])
    only_central = jackknife_table(batches, {"s": lambda p: 1.0 if p[0] == first else math.nan})
    assert not only_central["s"].estimates[0].has_interval
    assert only_central["s"].estimates[0].reason == "5 of 5 leave-one-out replicates are NaN: no interval"

    one = jackknife_table(batches[:1], {"s": lambda p: float(p.sum())})
    assert one["s"].estimates[0].reason == "1 batch: no interval (the jackknife needs >= 2)"
    assert one["s"].replicates.shape == (0, 1)
    quiet = jackknife_table(batches, {"s": lambda p: float(p.sum())}, replicates=False)
    assert quiet["s"].estimates[0].ok and not quiet["s"].estimates[0].has_interval
    assert quiet["s"].estimates[0].reason == ""


def test_a_table_needs_batches_rows_and_bins():
    with pytest.raises(ValueError, match="expected \\(batches, rows, bins\\)"):
        jackknife_table(np.ones((4, 5)), {"s": lambda p: 1.0})


def test_a_one_name_tuple_and_a_wrong_count_of_values():
    """A one-name tuple key unpacks its one value (the slab table asked for the Gaussian sigma alone
    crashed on it once); a statistic returning another count than its key names, or two keys naming one
    column, is refused."""
    batches = np.random.default_rng(9).normal(1.0, 0.1, size=(4, 2, 5))
    one = jackknife_table(batches, {("a",): lambda p: (float(p.sum()),)})
    plain = jackknife_table(batches, {"a": lambda p: float(p.sum())})
    assert one["a"].values.tolist() == plain["a"].values.tolist()
    with pytest.raises(ValueError, match="expected 2 values"):
        jackknife_table(batches, {("a", "b"): lambda p: (1.0,)})
    with pytest.raises(ValueError, match="name a column twice"):
        jackknife_table(batches, {"a": lambda p: 1.0, ("a", "b"): lambda p: (1.0, 2.0)})


@pytest.mark.parametrize("statistic", ["gaussian_sigma", "missed_fraction"])
def test_the_slab_table_gives_one_gaussian_statistic_alone_as_with_the_other(statistic):
    from mspsf.validate.batched import width_table

    z = np.linspace(-10, 10, 81)
    batches = np.random.default_rng(2).normal(np.exp(-(z**2) / 8), 0.01, size=(5, 2, z.size))
    alone = width_table(z, batches, [30.0, 60.0], statistics=[statistic])
    both = width_table(z, batches, [30.0, 60.0], statistics=["gaussian_sigma", "missed_fraction"])
    assert alone[statistic].values.tolist() == both[statistic].values.tolist()
    assert alone[f"{statistic}_stderr"].values.tolist() == both[f"{statistic}_stderr"].values.tolist()
