"""Shift/factor and attenuation fits on synthetic data generated from known parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest
from validate_synthetic import beam_tally, centres, fwhm_curve, w1_squared_raw

from mspsf.validate import (
    SlabOptions,
    attenuation_from_batches,
    cross_sections,
    fit_attenuation,
    fit_shift_factor,
    fwhm_model,
    shift_factor_from_profiles,
)
from mspsf.validate.shift_factor import raw_spread_variance

A, THETA2 = 0.0003, 0.2433  # 1/mm; HG g = 0.9
CASES = [(0.4611, 8.0, 2.0 / 3.0), (0.2, 5.0, 0.8), (0.1, 8.0, 2.0 / 3.0)]  # (b /mm, s0 mfp, k)


def w1_for(b: float):
    return lambda s: w1_squared_raw(s, A, b, THETA2)


def test_fwhm_model_matches_the_formula() -> None:
    s = np.linspace(0.0, 184.0, 47)
    b = 0.4611
    np.testing.assert_allclose(
        fwhm_model(s, 8.0, 2 / 3, scattering=b, w1_squared=w1_for(b)), fwhm_curve(s, 8.0, 2 / 3, A, b, THETA2)
    )


@pytest.mark.parametrize(("b", "s0", "k"), CASES)
def test_exact_data_recovers_the_parameters(b: float, s0: float, k: float) -> None:
    s = np.linspace(1.0, 184.0, 61)
    y = fwhm_curve(s, s0, k, A, b, THETA2)
    fit = fit_shift_factor(s, y, 0.01 * y + 0.01, scattering=b, w1_squared=w1_for(b))
    assert fit.ok, fit.reason
    assert fit.s0.value == pytest.approx(s0, abs=1e-4)
    assert fit.k.value == pytest.approx(k, rel=1e-4)
    assert fit.fit_range == pytest.approx((10.0 / b, 184.0))
    assert "10 mean free paths" in fit.fit_range_reason
    assert fit.shift_mm == pytest.approx(s0 / b, rel=1e-4)
    np.testing.assert_allclose(fit.predict(s), y, rtol=1e-4, atol=1e-6)
    unweighted = fit_shift_factor(s, y, scattering=b, w1_squared=w1_for(b))
    assert unweighted.s0.value == pytest.approx(s0, abs=1e-4) and unweighted.k.value == pytest.approx(
        k, rel=1e-4
    )


@pytest.mark.parametrize(("b", "s0", "k"), CASES[:2])
def test_covariance_intervals_cover_at_the_stated_level(b: float, s0: float, k: float) -> None:
    # 2 % + 0.05 mm Gaussian noise with the true errors given; 95 % intervals over 80 seeds. The
    # max(1, chi2/dof) scaling can only widen them, so coverage should be ~95 % or a bit more;
    # accept 0.87 .. 1.0 (the binomial std of the coverage is 2.4 %).
    s = np.linspace(1.0, 184.0, 61)
    y0 = fwhm_curve(s, s0, k, A, b, THETA2)
    err = 0.02 * y0 + 0.05
    hits_s0 = hits_k = 0
    pulls = []
    for seed in range(80):
        y = y0 + err * np.random.default_rng(seed).normal(size=s.size)
        fit = fit_shift_factor(s, y, err, scattering=b, w1_squared=w1_for(b))
        hits_s0 += fit.s0.low <= s0 <= fit.s0.high
        hits_k += fit.k.low <= k <= fit.k.high
        pulls.append((fit.k.value - k) / fit.k.stderr)
    assert 0.87 <= hits_s0 / 80 <= 1.0
    assert 0.87 <= hits_k / 80 <= 1.0
    assert abs(np.mean(pulls)) < 0.4  # unbiased: mean pull within ~3.5 standard errors of zero


def test_too_few_points_and_empty_ranges_give_nan_and_a_reason() -> None:
    b = 0.05  # 10 mean free paths = 200 mm: beyond a 184 mm tank
    s = np.linspace(1.0, 184.0, 30)
    y = fwhm_curve(s, 8.0, 2 / 3, A, b, THETA2)
    fit = fit_shift_factor(s, y, scattering=b, w1_squared=w1_for(b))
    assert not fit.ok and math.isnan(fit.s0.value) and "empty" in fit.reason
    fit = fit_shift_factor(s[:2], y[:2], scattering=0.4611, w1_squared=w1_for(0.4611), fit_range=(0.0, 200.0))
    assert not fit.ok and "too few points" in fit.reason
    all_nan = fit_shift_factor(s, np.full(s.size, np.nan), scattering=0.4611, w1_squared=w1_for(0.4611))
    assert not all_nan.ok and "too few points" in all_nan.reason
    assert not all_nan.s0_interval.ok


def test_nan_widths_are_dropped_and_counted() -> None:
    b = 0.4611
    s = np.linspace(1.0, 184.0, 61)
    y = fwhm_curve(s, 8.0, 2 / 3, A, b, THETA2)
    y[-5:] = np.nan  # e.g. profiles wider than the tally
    fit = fit_shift_factor(s, y, scattering=b, w1_squared=w1_for(b), fit_range=(30.0, 184.0))
    assert fit.ok and fit.fit_range_reason == "given by the caller"
    assert "5 distances" in fit.note and fit.n_points == int(np.sum((s >= 30.0) & np.isfinite(y)))
    assert fit.s0.value == pytest.approx(8.0, abs=1e-4)


def test_bad_model_inputs_raise() -> None:
    with pytest.raises(ValueError, match="scattering"):
        fit_shift_factor([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], scattering=0.0, w1_squared=w1_for(0.4))
    with pytest.raises(ValueError, match="fwhm"):
        fit_shift_factor([1.0, 2.0, 3.0], [1.0, 2.0], scattering=0.4, w1_squared=w1_for(0.4))
    with pytest.raises(ValueError, match="fit_range"):
        fit_shift_factor(
            [1.0, 2.0, 3.0], [1.0, 2.0, 3.0], scattering=0.4, w1_squared=w1_for(0.4), fit_range=(5, 1)
        )


def test_the_model_packages_w1_squared_recovers_the_curve() -> None:
    """``raw_spread_variance`` (mspsf.model's eq. 1 with absorption) fits the curve made from the same
    closed form (``fwhm_curve``, the tests' own copy): s0 = 8, k = 2/3 back."""
    b = 0.4611
    s = np.linspace(1.0, 184.0, 61)
    y = fwhm_curve(s, 8.0, 2 / 3, A, b, THETA2)
    fit = fit_shift_factor(s, y, scattering=b, w1_squared=raw_spread_variance(A, b, THETA2))
    assert fit.s0.value == pytest.approx(8.0, abs=1e-3) and fit.k.value == pytest.approx(2 / 3, rel=1e-3)


# --- attenuation --------------------------------------------------------------------------------------


def test_attenuation_exact_and_its_range_rule() -> None:
    c = 0.4614
    x = np.arange(0.5, 184.0, 1.0)
    fit = fit_attenuation(x, 3.0 * np.exp(-0.45 * c * x), extinction=c, scattering=0.4611)
    assert fit.c_eff.value == pytest.approx(0.45 * c, rel=1e-9)
    assert fit.ratio.value == pytest.approx(0.45, rel=1e-9)
    assert fit.log_amplitude == pytest.approx(math.log(3.0))
    # from 3 mfp (3 / c = 6.502 mm -> first bin centre 7.5) to where E is 3 decades lower than there:
    # 7.5 + 3 ln 10 / c_eff
    end = 7.5 + 3 * math.log(10) / (0.45 * c)
    assert fit.fit_range[0] == pytest.approx(7.5)
    assert end - 1.0 < fit.fit_range[1] <= end
    assert set(fit.quantities()) == {"c_eff[b=0.4611]", "c_eff_over_c[b=0.4611]"}


def test_attenuation_stops_at_the_first_non_positive_value() -> None:
    c = 0.4614
    x = np.arange(0.5, 100.0, 1.0)
    e = np.exp(-0.2 * x)
    e[20] = 0.0  # x = 20.5: no signal in this bin
    fit = fit_attenuation(x, e, extinction=c)
    assert fit.fit_range == (7.5, 19.5) and fit.c_eff.value == pytest.approx(0.2)
    explicit = fit_attenuation(x, e, extinction=c, fit_range=(10.0, 40.0))  # the zero is dropped
    assert (
        explicit.n_points == 29 and explicit.fit_range_reason
    )  # 30 bins in range, one zero == "given by the caller"


def test_attenuation_intervals_cover() -> None:
    # 3 % multiplicative Gaussian noise with its errors given; 95 % intervals over 80 seeds.
    c, c_eff = 0.4614, 0.2
    x = np.arange(0.5, 80.0, 1.0)
    hits = 0
    for seed in range(80):
        e = np.exp(-c_eff * x) * (1 + 0.03 * np.random.default_rng(seed).normal(size=x.size))
        fit = fit_attenuation(x, e, 0.03 * np.exp(-c_eff * x), extinction=c)
        hits += fit.c_eff.low <= c_eff <= fit.c_eff.high
    assert 0.87 <= hits / 80 <= 1.0


def test_the_options_reach_the_leaf_fits() -> None:
    """``options.decades`` ends the default c_eff range, ``(start, None)`` starts it, ``options.level``
    sets every interval's probability and ``options.min_mfp`` starts the s0/k range: each changes the
    fit as its definition says (a setting that did not reach the fit would leave it as the default's)."""
    c = 0.4614
    x = np.arange(0.5, 184.0, 1.0)
    e = 3.0 * np.exp(-0.45 * c * x)
    two = fit_attenuation(x, e, extinction=c, options=SlabOptions(decades=2.0))
    assert two.fit_range[1] <= 7.5 + 2 * math.log(10) / (0.45 * c) < two.fit_range[1] + 1.0
    late = fit_attenuation(x, e, extinction=c, fit_range=(20.0, None))
    assert late.fit_range[0] == 20.5 and late.fit_range[1] <= 20.5 + 3 * math.log(10) / (0.45 * c)
    noisy = e * (1 + 0.03 * np.random.default_rng(1).normal(size=x.size))
    wide, narrow = (
        fit_attenuation(x, noisy, extinction=c, options=SlabOptions(level=p)).c_eff for p in (0.99, 0.68)
    )
    assert (
        wide.level == 0.99 and narrow.level == 0.68 and wide.high - wide.low > 2 * (narrow.high - narrow.low)
    )
    b = 0.4611
    s = np.linspace(1.0, 184.0, 61)
    y = fwhm_curve(s, 8.0, 2 / 3, A, b, THETA2)
    w1 = raw_spread_variance(A, b, THETA2)
    for mfp in (10.0, 20.0):
        fit = fit_shift_factor(s, y, scattering=b, w1_squared=w1, options=SlabOptions(min_mfp=mfp))
        assert fit.fit_range[0] == pytest.approx(mfp / b)


def test_attenuation_bad_inputs() -> None:
    x = np.arange(0.5, 10.0, 1.0)
    fit = fit_attenuation(x, np.zeros_like(x), extinction=0.4614)
    assert not fit.ok and "too few points" in fit.reason and math.isnan(fit.ratio.value)
    with pytest.raises(ValueError, match="extinction"):
        fit_attenuation(x, np.ones_like(x), extinction=-1.0)
    with pytest.raises(ValueError, match="energy"):
        fit_attenuation(x, np.ones(3), extinction=0.4)
    with pytest.raises(ValueError, match="fit_range"):
        fit_attenuation(x, np.ones_like(x), extinction=0.4, fit_range=(1.0,))


# --- batched pipelines with bootstrap ------------------------------------------------------------------


def test_shift_factor_from_batched_profiles() -> None:
    # Gaussian beam profiles with sigma^2 = k w1^2(x - s0/b), 8 Poisson batches of 2e5 photons per
    # column, 0.1 mm z bins, single x columns (window 0). The FWHM extraction is unbiased to ~0.3 %, so
    # s0 is expected within 0.05 mfp and k within 1.5 %; with statistical weights the jackknife intervals
    # must be usable and
    # agree with the covariance ones within a factor 2.5.
    b, s0, k = 0.4611, 8.0, 2.0 / 3.0
    x = np.arange(0.5, 60.0, 1.0)
    z = centres(60.0, 0.1)
    tally = beam_tally(
        x,
        z,
        s0=s0,
        k=k,
        absorption=A,
        scattering=b,
        theta2=THETA2,
        photons_per_column=2e5,
        n_batches=8,
        seed=3,
    )
    distances = x[20::2]
    profiles, reasons = cross_sections(tally, x, z, distances, window=0.0)
    assert not any(reasons)
    fit = shift_factor_from_profiles(
        distances,
        z,
        profiles,
        scattering=b,
        w1_squared=w1_for(b),
        options=SlabOptions(weights="statistical", relative_error_floor=0.0),
    )
    assert fit.ok, fit.reason
    assert fit.s0.value == pytest.approx(s0, abs=0.05)
    assert fit.k.value == pytest.approx(k, rel=0.015)
    for boot, cov in ((fit.s0_interval, fit.s0), (fit.k_interval, fit.k)):
        assert boot.has_interval and boot.method == "jackknife-t"
        assert 1 / 2.5 < boot.stderr / cov.stderr < 2.5
    names = fit.quantities()
    assert set(names) == {"s0[b=0.4611]", "k[b=0.4611]"} and names["s0[b=0.4611]"] is fit.s0_interval


def test_shift_factor_from_one_batch_has_no_bootstrap() -> None:
    b = 0.4611
    x = np.arange(0.5, 60.0, 2.0)
    z = centres(60.0, 0.2)
    tally = beam_tally(
        x,
        z,
        s0=8,
        k=2 / 3,
        absorption=A,
        scattering=b,
        theta2=THETA2,
        photons_per_column=1e7,
        n_batches=1,
        seed=0,
    )
    profiles, _ = cross_sections(tally[0], x, z, x, window=0.0)
    fit = shift_factor_from_profiles(x, z, profiles, scattering=b, w1_squared=w1_for(b))
    assert fit.ok and fit.s0.has_interval
    assert not fit.s0_interval.has_interval and "1 batch: no interval" in fit.s0_interval.reason
    # no interval over batches: the quantity has none either (the covariance one only on request)
    assert fit.quantities()["s0[b=0.4611]"] is fit.s0_interval
    assert fit.quantities("covariance")["s0[b=0.4611]"] is fit.s0


def test_attenuation_from_batches() -> None:
    c, c_eff = 0.4614, 0.2
    x = np.arange(0.5, 60.0, 1.0)
    e = np.exp(-c_eff * x) * np.random.default_rng(5).normal(1.0, 0.03, size=(20, x.size))
    fit = attenuation_from_batches(x, e, extinction=c, scattering=0.4611)
    assert fit.c_eff_interval.low < c_eff < fit.c_eff_interval.high
    assert fit.ratio_interval.value == pytest.approx(fit.c_eff.value / c)
    # the known standard error of c_eff: 3 % / sqrt(20) per point, over the fitted points
    xs = x[(x >= fit.fit_range[0]) & (x <= fit.fit_range[1])]
    known = 0.03 / math.sqrt(20) / math.sqrt(np.sum((xs - xs.mean()) ** 2))
    assert fit.c_eff_interval.stderr == pytest.approx(known, rel=0.3)


def test_batched_pipelines_on_empty_tallies_give_nan_and_reasons() -> None:
    from mspsf.validate import width_table

    z = centres(10.0, 0.5)
    d = np.array([25.0, 30.0, 35.0, 40.0])
    empty = np.zeros((4, d.size, z.size))
    fit = shift_factor_from_profiles(d, z, empty, scattering=0.4611, w1_squared=w1_for(0.4611))
    assert not fit.ok and "too few points" in fit.reason and not fit.s0_interval.ok
    table = width_table(z, empty, d)
    assert np.all(np.isnan(table.fwhm.values)) and all("no signal" in r for r in table.fwhm_reason.values)
    assert all("no signal" in r for r in table.missed_fraction_reason.values)
    att = attenuation_from_batches(d, np.zeros((4, d.size)), extinction=0.4614)
    assert not att.ok and "too few points" in att.reason
    with pytest.raises(ValueError, match="profiles"):
        width_table(z, np.zeros((4, 3, z.size)), d)
