"""Widths of radial profiles against analytic values; each bound is shown to fail on a wrong input.

The wrong input throughout: the tally binned on edges shifted outwards by a quarter bin but read on
the nominal edges (a quarter-bin registration error). Synthetic profiles are exact annulus averages
(:mod:`mspsf.validate.radial_synthetic`, written from the formulas).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mspsf.validate import radial
from mspsf.validate import radial_synthetic as syn

SIGMA = 10.0  # mm, per-coordinate; 1 mm bins
GAUSS_FWHM = 2.0 * math.sqrt(2.0 * math.log(2.0))
EDGES = np.arange(0.0, 61.0)
QUARTER = 0.25


def gaussian(shift: float = 0.0, edges: np.ndarray = EDGES, sigma: float = SIGMA) -> np.ndarray:
    """The bin-averaged Gaussian, binned on ``edges + shift`` (shift = 0: correct)."""
    return syn.binned_gaussian(edges + shift, sigma)


def truncated_rms(sigma: float, r_max: float) -> float:
    """sqrt(<r^2>) of a 2-D Gaussian within r_max: 2 sigma^2 E[t | t < T], t ~ Exp(1), T = R^2/2sigma^2."""
    t = r_max**2 / (2 * sigma**2)
    return math.sqrt(2 * sigma**2 * (1 - t * math.exp(-t) / -math.expm1(-t)))


# -- second-moment radius --------------------------------------------------------------------------
# Bound: the piecewise-constant reading errs by second order in the bin width: +0.083 % at sigma =
# 10 bins (measured; it falls 4x when the bins halve, checked below). 0.15 % leaves margin; a quarter-bin
# shift moves the radius by -0.70 % (R = 6 sigma) and -0.50 % (r_max = 2.5 sigma).
RMS_BOUND = 0.0015


@pytest.mark.parametrize(("shift", "within"), [(0.0, True), (QUARTER, False)])
@pytest.mark.parametrize("r_max", [None, 25.0])
def test_second_moment_radius_is_sqrt2_sigma_up_to_truncation(shift, within, r_max):
    expected = truncated_rms(SIGMA, EDGES[-1] if r_max is None else r_max)
    value = radial.second_moment_radius(EDGES, gaussian(shift), r_max=r_max).value
    assert (abs(value / expected - 1) < RMS_BOUND) is within


def test_second_moment_radius_binning_error_is_second_order():
    errors = [
        radial.second_moment_radius(e, gaussian(edges=e)).value / (math.sqrt(2) * SIGMA) - 1
        for e in (EDGES, np.arange(0.0, 60.25, 0.5))
    ]
    assert 3.5 < errors[0] / errors[1] < 4.5


# -- encircled radius ------------------------------------------------------------------------------
# Bound: linear-in-r^2 interpolation of the exact edge powers errs by +0.084 % (f = 0.5) and +0.125 %
# (f = 0.9) at sigma = 10 bins (measured); 0.2 % leaves margin.
ENCIRCLED_BOUND = 0.002


@pytest.mark.parametrize(("fraction", "r_top"), [(0.5, 60.0), (0.9, 60.0), (0.5, 20.0), (0.9, 20.0)])
def test_encircled_radius_of_gaussian(fraction, r_top):
    edges = EDGES[EDGES <= r_top]
    # A Gaussian holds 1 - exp(-R^2 / 2 sigma^2) within R: the truncated range rescales the fraction.
    effective = fraction * -math.expm1(-(r_top**2) / (2 * SIGMA**2))
    expected = SIGMA * math.sqrt(-2 * math.log(1 - effective))
    error = radial.encircled_radius(edges, gaussian(0.0, edges), fraction).value / expected - 1
    shifted = radial.encircled_radius(edges, gaussian(QUARTER, edges), fraction).value / expected - 1
    assert abs(error) < ENCIRCLED_BOUND
    # The quarter-bin shift moves r50 by -0.83 % (R = 6 sigma) and -0.55 % (R = 2 sigma), r90 by
    # -0.59 % (R = 6 sigma), all caught; r90 within R = 2 sigma only by -0.15 %, which the bound misses.
    if (fraction, r_top) != (0.9, 20.0):
        assert abs(shifted) > ENCIRCLED_BOUND


def test_encircled_radius_truncation_matters():
    # R = 2 sigma holds 86.5 % of the power: its "90 %" radius is 1.76 sigma, not 2.15 sigma.
    value = radial.encircled_radius(EDGES[:21], gaussian(edges=EDGES[:21]), 0.9).value
    assert value / (SIGMA * math.sqrt(-2 * math.log(0.1))) < 0.85


# -- smooth FWHM -----------------------------------------------------------------------------------
# Bounds from the measured bias (docs/radial_widths.md): noise-free, a Gaussian is exact to 2e-5 for
# sigma = 3-100 bins (the model contains it); a 5 % halo 4x wider -0.79 %, a 1/r cusp plus an axial
# line -0.64 %. A quarter-bin shift moves the FWHM by -1.3 % (Gaussian), -1.9 % (halo), -1.8 % (cusp).


def halo_profile(shift: float = 0.0) -> tuple[np.ndarray, np.ndarray, float]:
    edges = np.arange(0.0, 241.0)
    density = syn.binned_gaussian(edges + shift, SIGMA) + syn.binned_gaussian(edges + shift, 4 * SIGMA, 0.05)
    truth = syn.fwhm_of(lambda r: math.exp(-(r**2) / 200) + 0.05 * math.exp(-(r**2) / 3200), 50.0)
    return edges, density, truth


def cusp_profile(shift: float = 0.0) -> tuple[np.ndarray, np.ndarray, float]:
    """Gaussian core + 1/r cusp (cut off at sigma/4; 3 % of the core's power) + first collisions on the axis.

    The cusp is 1.5e-6 of the core at r_half: the true FWHM is the core's.
    """
    edges = np.arange(0.0, 241.0)
    e = edges + shift
    density = syn.binned_gaussian(e, SIGMA) + syn.binned_cusp(e, 1.6, SIGMA / 4) + syn.axial_line(e, 63.0)
    return edges, density, GAUSS_FWHM * SIGMA


@pytest.mark.parametrize(("shift", "within"), [(0.0, True), (QUARTER, False)])
@pytest.mark.parametrize("sigma", [3.0, 10.0, 30.0])
def test_fwhm_smooth_of_gaussian(shift, within, sigma):
    edges = np.arange(0.0, math.ceil(6 * sigma) + 1.0)
    value = radial.fwhm_smooth(edges, gaussian(shift, edges, sigma)).value
    assert (abs(value / (GAUSS_FWHM * sigma) - 1) < 1e-4) is within


@pytest.mark.parametrize(("shift", "within"), [(0.0, True), (QUARTER, False)])
@pytest.mark.parametrize("profile", [halo_profile, cusp_profile])
def test_fwhm_smooth_with_halo_or_axial_singularities(shift, within, profile):
    edges, density, truth = profile(shift)
    assert (abs(radial.fwhm_smooth(edges, density).value / truth - 1) < 0.01) is within


@pytest.mark.parametrize(("shift", "within"), [(0.0, True), (QUARTER, False)])
def test_fwhm_smooth_bias_under_poisson_noise(shift, within):
    # 60 profiles of 1e5 events (1.3-1.7 % noise per bin at half maximum): the mean error stays within
    # the 1 % bound, ~3 standard errors of the mean (s.e. 0.17-0.25 %) included; seed fixed.
    rng = np.random.default_rng(20261215)
    for edges, density, truth in (
        (EDGES, gaussian(shift), GAUSS_FWHM * SIGMA),
        halo_profile(shift),
        cusp_profile(shift),
    ):
        noisy = syn.noisy_batches(edges, density, 1e5, 60, rng)
        errors = np.array([radial.fwhm_smooth(edges, p).value for p in noisy]) / truth - 1
        assert np.all(np.isfinite(errors))
        assert bool(abs(errors.mean()) < 0.01) is within


def test_naive_fwhm_is_thrown_by_axial_singularities():
    edges, density, truth = cusp_profile()
    assert abs(radial.fwhm_naive(EDGES, gaussian()).value / (GAUSS_FWHM * SIGMA) - 1) < 0.002
    assert radial.fwhm_naive(edges, density).value / truth < 0.5


def test_fwhm_smooth_without_enough_core_bins_says_why():
    edges = np.arange(0.0, 13.0)
    estimate = radial.fwhm_smooth(edges, gaussian(edges=edges, sigma=1.5))
    assert not estimate.ok
    assert "needs at least" in estimate.reason


def test_fwhm_smooth_of_a_ring_says_the_core_does_not_fall():
    """A profile that rises off the axis before it falls (ln density = 0.004 r^2 - 2e-5 r^4, a ring at
    r = 10 mm) has no core: its fit crosses half its peak at r = 17.7 mm only after rising, so the
    FWHM is NaN with the reason. Without the monotonicity check of the half radius 35.3 mm was
    returned as the FWHM (tried)."""
    edges = np.arange(0.0, 41.0)
    u = (0.5 * (edges[1:] + edges[:-1])) ** 2
    estimate = radial.fwhm_smooth(edges, np.exp(0.004 * u - 2e-5 * u**2))
    assert not estimate.ok
    assert "does not fall monotonically" in estimate.reason


# -- conditioning ----------------------------------------------------------------------------------


@pytest.mark.parametrize(("sigma", "flagged"), [(10.0, False), (100.0, False), (150.0, True)])
def test_conditioning_of_gaussian_follows_its_slope(sigma, flagged):
    # For a Gaussian, r(level) = sigma sqrt(2 ln(peak / level)): a peak 1 % lower or higher moves
    # r_half by 0.0085 sigma (0.85 bins at sigma = 100 bins, 1.27 at 150): flagged past one bin.
    edges = np.arange(0.0, 3 * sigma + 1.0)
    result = radial.fwhm_conditioning(edges, gaussian(edges=edges, sigma=sigma))
    r_half = sigma * math.sqrt(2 * math.log(2))
    moves = [abs(sigma * math.sqrt(2 * math.log(2 / c)) - r_half) for c in (0.99, 1.01)]
    assert result.r_half == pytest.approx(r_half, rel=2e-3)
    assert result.shift == pytest.approx(max(moves), rel=0.03)
    assert result.ill_conditioned is flagged
    assert ("ill-conditioned" in result.reason) is flagged


def flat_halo_profile(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float]:
    """A small core (sigma 3 bins, height 0.5) on a broad halo: a plateau falling from 0.52 to 0.48
    over 40 mm (0.2 % of itself per bin), then steeply; Poisson-noisy (1e5 events). True peak 1.02."""
    edges = np.arange(0.0, 81.0)
    r = 0.5 * (edges[:-1] + edges[1:])
    expected = syn.binned_gaussian(edges, 3.0, 0.5) + (0.52 - 0.001 * r) * np.exp(-((r / 40.0) ** 8))
    return edges, syn.noisy_batches(edges, expected, 1e5, 1, rng)[0], 1.02


def test_conditioning_flags_small_noisy_core_on_flat_halo():
    # Half of any peak estimate within +-4 % of the true one lies on the plateau, where 1 % of the peak
    # (0.005) is 5 bins of it: flagged for the true peak and for estimates 3 % off either way.
    edges, noisy, true_peak = flat_halo_profile(np.random.default_rng(5))
    for peak in true_peak * np.array([0.97, 1.0, 1.03]):
        result = radial.fwhm_conditioning(edges, noisy, peak=peak)
        assert result.ill_conditioned
        assert 1.5 < result.shift_bins < 12
        assert "ill-conditioned" in result.reason


# -- jackknife table -------------------------------------------------------------------------------


@pytest.mark.parametrize("batches", [8, 16])
def test_jackknife_intervals_cover_at_nominal_level(batches):
    # 200 synthetic runs (seed fixed) of B batches, 1e5 events each; the 95 % intervals must cover the
    # statistic of the noise-free binned profile in 0.90-0.98 of runs (binomial s.d. 0.015 at 0.95).
    # Asking for 68 % intervals instead must fail the same bounds: the check can tell.
    rng = np.random.default_rng(11 + batches)
    names = ("rms_radius", "r50", "r90")
    truth = {n: radial.RADIAL_STATISTICS[n](EDGES, gaussian()).value for n in names}
    covered = {(n, level): 0 for n in names for level in (0.95, 0.68)}
    for _ in range(200):
        runs = syn.noisy_batches(EDGES, gaussian(), 1e5, batches, rng)
        for level in (0.95, 0.68):
            for n, est in radial.radial_width_table(EDGES, runs, statistics=names, level=level).items():
                covered[n, level] += est.low <= truth[n] <= est.high
    for n in names:
        assert 0.90 <= covered[n, 0.95] / 200 <= 0.98, n
        assert not 0.90 <= covered[n, 0.68] / 200 <= 0.98, n


@pytest.mark.slow
def test_jackknife_covers_smooth_fwhm_with_axial_singularities():
    # As above for the smooth FWHM of the cusp + axial-line profile, B = 8 (about 10 s).
    rng = np.random.default_rng(8)
    edges, density, _ = cusp_profile()
    truth = radial.fwhm_smooth(edges, density).value
    covered = {0.95: 0, 0.68: 0}
    for _ in range(200):
        runs = syn.noisy_batches(edges, density, 1e5, 8, rng)
        for level in covered:
            est = radial.radial_width_table(edges, runs, statistics=["fwhm_smooth"], level=level)[
                "fwhm_smooth"
            ]
            covered[level] += est.low <= truth <= est.high
    assert 0.90 <= covered[0.95] / 200 <= 0.98
    assert not 0.90 <= covered[0.68] / 200 <= 0.98


def test_width_table_values_and_failures():
    runs = syn.noisy_batches(EDGES, gaussian(), 1e5, 8, np.random.default_rng(1))
    table = radial.radial_width_table(EDGES, runs)
    assert set(table) == set(radial.RADIAL_STATISTICS)
    for estimate in table.values():
        assert estimate.method == "jackknife-t"
        assert estimate.low < estimate.value < estimate.high
    single = radial.radial_width_table(EDGES, runs[:1], statistics=["r50"])["r50"]
    assert single.ok and not single.has_interval and single.reason.startswith("1 batch: no interval")
    empty = radial.radial_width_table(EDGES, np.zeros((4, 60)))["fwhm_smooth"]
    assert not empty.ok and "no signal" in empty.reason


# -- laser-plane profile and argument checks -------------------------------------------------------


def test_laser_plane_profile_reads_density_at_abs_z():
    density = np.stack([gaussian(), 2 * gaussian()])
    z = np.array([-59.5, -10.2, -0.5, 0.5, 10.2, 59.5, 61.0])
    plane = radial.laser_plane_profile(EDGES, density, z)
    assert plane.shape == (2, 7)
    np.testing.assert_array_equal(plane[:, :6], plane[:, 5::-1])
    assert plane[0, 1] == density[0, 10] and plane[1, 2] == density[1, 0]
    assert np.all(np.isnan(plane[:, 6]))


def test_bad_data_gives_nan_with_reason():
    for function in (radial.second_moment_radius, radial.fwhm_naive, radial.fwhm_smooth):
        assert "no signal" in function(EDGES, np.zeros(60)).reason
    flat = radial.fwhm_naive(EDGES, np.ones(60))
    assert not flat.ok and "half its maximum" in flat.reason


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: radial.second_moment_radius(EDGES + 1, gaussian()), "r_edges"),
        (lambda: radial.second_moment_radius(EDGES, gaussian()[:-1]), "density"),
        (lambda: radial.second_moment_radius(EDGES, gaussian(), r_max=100.0), "r_max"),
        (lambda: radial.encircled_radius(EDGES, gaussian(), 1.0), "fraction"),
        (lambda: radial.fwhm_smooth(EDGES, gaussian(), floor=0.5), "floor"),
        (lambda: radial.fwhm_smooth(EDGES, np.stack([gaussian()] * 2)), "radial_width_table"),
        (lambda: radial.fwhm_conditioning(EDGES, gaussian(), peak=-1.0), "peak"),
        (lambda: radial.radial_width_table(EDGES, gaussian()), "density_batches"),
        (lambda: radial.radial_width_table(EDGES, gaussian()[None], statistics=["fwhm"]), "unknown"),
        (lambda: radial.laser_plane_profile(EDGES, gaussian(), [[0.0]]), "z_centres"),
    ],
)
def test_programmer_errors_raise(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize(("sigma", "cusp"), [(4.0, 0.0), (5.0, 3.0), (6.0, 1.0)])
def test_fwhm_smooth_moves_continuously_with_the_profile(sigma, cusp):
    """The core FWHM as a halo grows in 80 small steps (0-20 % of the core's height, 3x wider), with
    and without a 1/r cusp: the change from step to step varies by at most 0.5 of its median (0.22-0.32
    measured; the window's end is linear between bin centres, so the curve has kinks, not jumps). A
    window chosen in whole bins (the estimator before issue 23) jumped when a bin entered or left: its
    second differences reached 2.4-3.5 median steps, which this bound fails."""
    edges = np.arange(0.0, 121.0)
    core = syn.binned_gaussian(edges, sigma) + syn.binned_cusp(edges, cusp, 1.0)
    heights = np.linspace(0.0, 0.2, 81)
    values = np.array(
        [radial.fwhm_smooth(edges, core + syn.binned_gaussian(edges, 3 * sigma, h)).value for h in heights]
    )
    steps = np.diff(values)
    assert np.all(steps > 0)
    assert np.abs(np.diff(steps)).max() < 0.5 * np.median(steps)
