"""Bootstrap over seed batches and the plain standard error, against known spreads."""

from __future__ import annotations

import math

import numpy as np
import pytest
from validate_synthetic import binned_normal, centres, poisson_profile

from mspsf.validate import (
    Estimate,
    bootstrap,
    bootstrap_replicates,
    estimate_from_replicates,
    fwhm,
    standard_error,
)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bootstrap_std_of_the_mean_matches_the_known_value(seed: int) -> None:
    # 100 batches from N(5, 2): the standard error of their mean is 2 / sqrt(100) = 0.2. The bootstrap
    # estimate carries the sample std's own ~7 % scatter; accept 20 %.
    batches = np.random.default_rng(seed).normal(5.0, 2.0, size=100)
    est = bootstrap(batches, np.mean, n_resamples=1000, seed=seed)
    assert est.stderr == pytest.approx(0.2, rel=0.2)
    assert est.low < 5.0 < est.high or abs(est.value - 5.0) > 2 * 0.2
    assert est.method == "bootstrap-percentile" and est.level == 0.95
    se = standard_error(batches)
    assert se.stderr == pytest.approx(0.2, rel=0.2)
    assert se.method == "standard-error"


def test_bootstrap_std_of_a_fwhm_matches_repeated_experiments() -> None:
    # The known std of the combined FWHM comes from 200 independent repetitions of a 16-batch run;
    # the bootstrap over one run's batches should match it within 20 %.
    z = centres(12, 0.1)
    density = binned_normal(z, 2.0)

    def run(rng: np.random.Generator) -> np.ndarray:
        return np.stack([poisson_profile(density, 0.1, 2e4, rng) for _ in range(16)])

    def width(mean: np.ndarray) -> float:
        return fwhm(z, mean).value

    rng = np.random.default_rng(7)
    known = np.std([width(run(rng).mean(axis=0)) for _ in range(200)], ddof=1)
    est = bootstrap(run(np.random.default_rng(8)), width, n_resamples=500)
    assert est.stderr == pytest.approx(known, rel=0.2)
    per_batch = standard_error(run(np.random.default_rng(9)), width)
    assert per_batch.stderr == pytest.approx(known, rel=0.25)


def test_percentile_and_basic_intervals() -> None:
    reps = np.linspace(0.0, 4.0, 401)  # skewed relative to the value 1
    p = estimate_from_replicates(1.0, reps, n_batches=50, level=0.9, method="percentile")
    b = estimate_from_replicates(1.0, reps, n_batches=50, level=0.9, method="basic")
    assert (p.low, p.high) == pytest.approx((0.2, 3.8))
    assert (b.low, b.high) == pytest.approx((2 * 1.0 - 3.8, 2 * 1.0 - 0.2))


def test_fixed_seed_is_reproducible_and_seeds_differ() -> None:
    batches = np.random.default_rng(3).normal(size=(30, 4))
    a = bootstrap_replicates(batches, lambda m: m, n_resamples=50, seed=11)
    b = bootstrap_replicates(batches, lambda m: m, n_resamples=50, seed=11)
    c = bootstrap_replicates(batches, lambda m: m, n_resamples=50, seed=12)
    np.testing.assert_array_equal(a, b)
    assert a.shape == (50, 4) and not np.array_equal(a, c)


def test_one_batch_gives_a_value_without_interval() -> None:
    est = bootstrap(np.array([[1.0, 2.0]]), lambda m: float(m.sum()))
    assert est.value == 3.0 and not est.has_interval and "one batch" in est.reason
    se = standard_error(np.array([4.0]))
    assert se.value == 4.0 and math.isnan(se.stderr) and "need >= 2" in se.reason


def test_statistic_failures_are_reported_not_raised() -> None:
    # NaN on the combined estimate: NaN with the statistic's own reason
    est = bootstrap(np.zeros((10, 5)), lambda m: Estimate.failed("profile has no signal"), n_resamples=20)
    assert not est.ok and est.reason == "profile has no signal"
    # a few failing replicates are dropped and counted; most failing makes the interval NaN
    reps = np.concatenate([np.linspace(0, 1, 95), np.full(5, np.nan)])
    some = estimate_from_replicates(0.5, reps, n_batches=20)
    assert some.has_interval and "5 of 100" in some.note
    many = estimate_from_replicates(0.5, np.concatenate([reps[:50], np.full(50, np.nan)]), n_batches=20)
    assert many.ok and not many.has_interval and "finite" in many.reason


def test_programmer_errors() -> None:
    with pytest.raises(ValueError, match="method"):
        estimate_from_replicates(1.0, [1.0, 2.0], n_batches=5, method="bca")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="level"):
        estimate_from_replicates(1.0, [1.0, 2.0], n_batches=5, level=95)
    with pytest.raises(ValueError, match="scalar"):
        bootstrap(np.ones((5, 3)), lambda m: m, n_resamples=5)
    with pytest.raises(ValueError, match="batches"):
        standard_error(np.ones((5, 3)))
