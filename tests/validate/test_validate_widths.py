"""Widths of synthetic profiles of known width (expected values from the generator's parameters)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from validate_synthetic import GAUSS_FWHM, binned_normal, centres, mixture, poisson_profile

from mspsf.validate import fwhm, gaussian_fit, missed_fraction, peak_height, rms_width
from mspsf.validate.options import SlabOptions


def mixture_fwhm(sigma_core: float, sigma_wide: float, f: float) -> float:
    """FWHM of the continuous mixture density, solved from its formula."""

    def density(u: float) -> float:
        return (1 - f) * math.exp(-(u**2) / (2 * sigma_core**2)) / sigma_core + f * math.exp(
            -(u**2) / (2 * sigma_wide**2)
        ) / sigma_wide

    half = density(0.0) / 2
    return 2 * brentq(lambda u: density(u) - half, 0.0, 10 * sigma_wide)


def test_fwhm_of_a_finely_binned_gaussian_is_2_35482_sigma() -> None:
    z = centres(20, 0.01)
    for sigma in (0.5, 1.0, 3.0):
        assert fwhm(z, binned_normal(z, sigma)).value == pytest.approx(GAUSS_FWHM * sigma, rel=1e-3)


@pytest.mark.parametrize("offset", [0.0, 0.25, 0.5])
@pytest.mark.parametrize(("sigma_bins", "fwhm_tol"), [(1.5, 0.05), (2.0, 0.025), (4.0, 0.01)])
def test_coarse_binning(sigma_bins: float, fwhm_tol: float, offset: float) -> None:
    # Bin averages of a Gaussian whose centre sits `offset` bins off a bin centre. Bin averaging and
    # linear interpolation widen the FWHM (documented bounds: +5 % at 1.5 bins, +2 % at 2 bins); the
    # bin-averaged Gaussian fit recovers sigma exactly whatever the binning.
    dz = 1.0
    z = centres(40, dz)
    sigma = sigma_bins * dz
    p = binned_normal(z, sigma, center=offset * dz)
    w = fwhm(z, p).value
    assert GAUSS_FWHM * sigma * 0.995 <= w <= GAUSS_FWHM * sigma * (1 + fwhm_tol)
    fit = gaussian_fit(z, p)
    assert fit.sigma.value == pytest.approx(sigma, rel=2e-3)
    assert fit.center == pytest.approx(offset * dz, abs=2e-3)
    assert rms_width(z, p).value == pytest.approx(sigma, rel=5e-3)  # Sheppard-corrected


def test_rms_width_of_a_pure_gaussian_is_sigma() -> None:
    z = centres(30, 0.1)
    p = binned_normal(z, 2.5)
    assert rms_width(z, p).value == pytest.approx(2.5, rel=1e-3)
    assert rms_width(z, p, center=0.0).value == pytest.approx(2.5, rel=1e-3)
    # a window cuts the tails: at 3 sigma the truncated-Gaussian rms is 0.9866 sigma
    assert rms_width(z, p, window=7.5).value == pytest.approx(0.9866 * 2.5, rel=3e-3)


def test_rms_width_of_a_mixture_is_its_second_moment() -> None:
    z = centres(80, 0.1)
    f, s1, s2 = 0.2, 1.0, 8.0
    assert rms_width(z, mixture(z, s1, s2, f)).value == pytest.approx(
        math.sqrt((1 - f) * s1**2 + f * s2**2), rel=2e-3
    )


@pytest.mark.parametrize(("f", "ratio"), [(0.0, 5.0), (0.1, 10.0), (0.2, 8.0), (0.3, 6.0)])
def test_mixture_noiseless(f: float, ratio: float) -> None:
    # Core sigma 1 mm on 0.25 mm bins plus a wide component `ratio` times wider with weight f.
    z = centres(80, 0.25)
    p = mixture(z, 1.0, ratio, f)
    assert fwhm(z, p).value == pytest.approx(mixture_fwhm(1.0, ratio, f), rel=0.01)
    fit = gaussian_fit(z, p)
    assert fit.sigma.value == pytest.approx(1.0, rel=0.01)
    # documented accuracy of the missed fraction: within ~0.01 for a wide part >= 5 times wider
    assert fit.missed_fraction.value == pytest.approx(f, abs=0.012)
    # without the pedestal the Gaussian absorbs part of the wide component (documented bias)
    plain = gaussian_fit(z, p, pedestal=False)
    if f > 0:
        assert plain.missed_fraction.value < fit.missed_fraction.value
        assert plain.sigma.value > fit.sigma.value


def test_mixture_with_poisson_noise() -> None:
    # 1e6 photons per profile: the peak bin (0.25 mm of a sigma = 1 mm core, weight 0.8) holds ~8e4
    # counts (0.35 % noise). Bounds over 20 seeds: FWHM and sigma within 2 %, missed fraction within
    # 0.02 of the mixture weight; their means within 0.5 %, 0.5 % and 0.005.
    z = centres(50, 0.25)
    f, ratio = 0.2, 8.0
    density = mixture(z, 1.0, ratio, f)
    true_fwhm = mixture_fwhm(1.0, ratio, f)
    widths, sigmas, missed = [], [], []
    for seed in range(20):
        p = poisson_profile(density, 0.25, 1e6, np.random.default_rng(seed))
        widths.append(fwhm(z, p).value)
        fit = gaussian_fit(z, p)
        sigmas.append(fit.sigma.value)
        missed.append(fit.missed_fraction.value)
    assert np.all(np.abs(np.array(widths) / true_fwhm - 1) < 0.02)
    assert np.all(np.abs(np.array(sigmas) - 1.0) < 0.02)
    assert np.all(np.abs(np.array(missed) - f) < 0.02)
    assert np.mean(widths) == pytest.approx(true_fwhm, rel=0.005)
    assert np.mean(sigmas) == pytest.approx(1.0, rel=0.005)
    assert np.mean(missed) == pytest.approx(f, abs=0.005)


def test_gaussian_fit_stderr_matches_the_scatter() -> None:
    # At 1e5 photons (1.1 % noise in the peak bin) the covariance standard error of sigma should match
    # the scatter of sigma over 100 independent profiles within 20 % (the scatter's own sampling error
    # is ~7 %), and sigma stays unbiased (mean within 3 standard errors of the mean).
    z = centres(50, 0.25)
    density = mixture(z, 1.0, 8.0, 0.2)
    fits = [
        gaussian_fit(z, poisson_profile(density, 0.25, 1e5, np.random.default_rng(s))) for s in range(100)
    ]
    sigmas = np.array([fit.sigma.value for fit in fits])
    stderr = np.mean([fit.sigma.stderr for fit in fits])
    assert stderr == pytest.approx(np.std(sigmas, ddof=1), rel=0.2)
    assert abs(np.mean(sigmas) - 1.0) < 3 * np.std(sigmas) / 10


def test_gaussian_noise_sigma_interval_covers() -> None:
    # Additive Gaussian noise of 1 % of the peak, errors given: the 95 % covariance interval on sigma
    # should cover the truth in roughly 95 % of 40 seeds (accept >= 85 %).
    z = centres(10, 0.1)
    truth = 1.3
    clean = np.exp(-(z**2) / (2 * truth**2))
    covered = 0
    for seed in range(40):
        p = clean + np.random.default_rng(seed).normal(0.0, 0.01, z.size)
        fit = gaussian_fit(z, p, binned=False, errors=np.full(z.size, 0.01))
        covered += fit.sigma.low <= truth <= fit.sigma.high
    assert covered >= 34


def test_wide_noisy_profile_fwhm_is_unbiased() -> None:
    # A profile 470 bins wide at ~2 % noise per bin: the running-mean crossings keep the FWHM unbiased
    # (mean over 30 seeds within 0.5 %), where raw outermost crossings would be biased upwards.
    z = centres(120, 0.1)
    sigma = 20.0
    density = binned_normal(z, sigma)
    widths = [
        fwhm(z, poisson_profile(density, 0.1, 2e6, np.random.default_rng(s))).value / (GAUSS_FWHM * sigma)
        for s in range(30)
    ]
    assert np.mean(widths) == pytest.approx(1.0, abs=0.005)
    raw = [
        fwhm(z, poisson_profile(density, 0.1, 2e6, np.random.default_rng(s)), smoothing=0.0).value
        / (GAUSS_FWHM * sigma)
        for s in range(30)
    ]
    assert np.mean(raw) > np.mean(widths)


def test_peak_height_between_bins() -> None:
    z = np.arange(-5.0, 5.0) + 0.5
    p = np.exp(-(z**2) / 8)
    assert peak_height(z, p).value == pytest.approx(1.0, abs=0.005)
    assert peak_height(z, p, peak="max").value == pytest.approx(math.exp(-1 / 32))
    assert peak_height(z, p, peak="smoothed").value < 1.0


@pytest.mark.parametrize(
    ("profile", "needle"),
    [
        (np.zeros(41), "no signal"),
        (np.full(41, np.nan), "NaN"),
        (-np.ones(41), "no signal"),
        (np.where(np.arange(41) == 3, np.nan, 1.0), "non-finite"),
    ],
)
def test_bad_profiles_give_nan_and_a_reason(profile: np.ndarray, needle: str) -> None:
    z = np.linspace(-10, 10, 41)
    for result in (
        fwhm(z, profile),
        gaussian_fit(z, profile).sigma,
        gaussian_fit(z, profile).missed_fraction,
        rms_width(z, profile),
        peak_height(z, profile),
    ):
        assert math.isnan(result.value)
        assert needle in result.reason


def test_profile_wider_than_the_tally() -> None:
    z = np.linspace(-5, 5, 21)
    p = np.exp(-(z**2) / (2 * 10.0**2))
    result = fwhm(z, p)
    assert math.isnan(result.value) and "half maximum" in result.reason


def test_unresolved_profile_gives_a_reason() -> None:
    # A single-bin spike on a 5-bin axis: the window is widened to all 5 bins, fewer than the 6 needed
    # for amplitude, centre, sigma and pedestal; with a fixed centre and no pedestal 4 bins suffice.
    z = np.linspace(-2, 2, 5)
    p = np.array([0.0, 0.1, 1.0, 0.1, 0.0])
    fit = gaussian_fit(z, p)
    assert not fit.ok and "need >= 6" in fit.reason and math.isnan(fit.missed_fraction.value)
    simple = gaussian_fit(z, p, pedestal=False, options=SlabOptions(center=0.0))
    assert simple.ok and 0 < simple.sigma.value < 1.0


def test_missed_fraction_of_a_scaled_profile() -> None:
    z = centres(20, 0.05)
    core = binned_normal(z, 1.0)
    fit = gaussian_fit(z, core)
    assert missed_fraction(z, core, fit).value == pytest.approx(0.0, abs=1e-4)
    assert missed_fraction(z, core / 0.75, fit).value == pytest.approx(0.25, abs=1e-4)


def test_programmer_errors_raise_value_error_naming_the_parameter() -> None:
    z = np.linspace(-1, 1, 11)
    with pytest.raises(ValueError, match="profile"):
        fwhm(z, np.ones(10))
    with pytest.raises(ValueError, match="z"):
        fwhm(z[::-1], np.ones(11))
    with pytest.raises(ValueError, match="floor"):
        gaussian_fit(z, np.ones(11), options=SlabOptions(gaussian_floor=1.5))
    with pytest.raises(ValueError, match="peak"):
        fwhm(z, np.ones(11), peak="best")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="window"):
        rms_width(z, np.ones(11), window=-1.0)


def test_spike_on_a_halo_does_not_break_the_smoothed_crossings() -> None:
    # A one-bin spike at 1.5 x the halo peak: half maximum lies above most of the halo, the running
    # mean flattens the spike below it, and the raw crossings must be kept (no exception).
    z = centres(60, 0.1)
    halo = binned_normal(z, 10.0)
    p = halo.copy()
    p[z.size // 2] += 0.5 * halo.max()
    w = fwhm(z, p)
    assert w.ok and 0 < w.value < GAUSS_FWHM * 10.0


@settings(max_examples=80, deadline=None)
@given(
    st.lists(
        st.one_of(
            st.floats(min_value=-1e6, max_value=1e6, allow_nan=False),
            st.just(0.0),
            st.just(float("nan")),
            st.just(float("inf")),
        ),
        min_size=3,
        max_size=40,
    )
)
def test_widths_never_raise_on_bad_data(values: list[float]) -> None:
    # Any data (zeros, NaN, inf, negative, spiky) gives a number or NaN with a reason, never an exception.
    p = np.array(values)
    z = np.arange(p.size, dtype=np.float64)
    for result in (
        fwhm(z, p),
        peak_height(z, p),
        rms_width(z, p),
        gaussian_fit(z, p).sigma,
        gaussian_fit(z, p).missed_fraction,
    ):
        assert result.ok or result.reason
