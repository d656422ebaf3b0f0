"""The radial (order, r, x) tallies against the slab tallies, the collision score and closed forms.

One run of 16 independent batches (seeds 40-55, 2.5e5 photons each, b = 0.2 /mm, HG g = 0.9,
a = 0.0003 /mm, the validation tank) serves every test. Agreement is judged on the per-batch
differences of two estimators (they share photons, so their errors are correlated), by one of two
statistics, each with a bound derived from its null distribution (t on 15 degrees of freedom):

- :func:`mean_z2`, the mean of z^2 = (mean difference / its standard error)^2 over many bins that share
  few photons (E[z^2] = 15/13 = 1.15, sd 1.84 per bin): bound :data:`Z2_BOUND` = 2.0, many standard
  deviations above its expectation over the thousands of bins compared;
- :func:`total_z`, the t statistic of the difference summed over bins that share photons (the bins of
  one profile, or of one beam: a mean of their z^2 has a far wider null spread than independent bins
  would, 0.35-2.86 measured where the bound 2.0 assumed 1.15 +- 0.47): ``|t| <`` :data:`T_BOUND` = 4
  (two-sided false-alarm probability 0.12 % per statistic on 15 degrees of freedom).

Each test also shows that its bound catches a deliberately wrong input. The measured ranges in the
docstrings are over the test's seeds and six seed bases drawn at random (580158635, 857676223,
82233926, 3803390, 500334712, 162623299; ``studies/radial_test_seeds.py``).
"""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest
from scipy import stats

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.mc.result import TankResult
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium, Tank
from mspsf.validate.profiles import cross_sections
from mspsf.validate.radial_profiles import radial_profiles, slab_weights

B, A = 0.2, 0.0003
BATCHES = 16
Z2_BOUND = 2.0
T_BOUND = 4.0
assert 2 * stats.t.sf(T_BOUND, BATCHES - 1) < 0.0015  # the false-alarm probability stated above


def mean_z2(batches: np.ndarray) -> float:
    """Mean over bins of (mean / standard error)^2 of per-batch differences (batches on axis 0)."""
    mean = batches.mean(axis=0)
    se = batches.std(axis=0, ddof=1) / math.sqrt(batches.shape[0])
    ok = se > 0
    return float(np.mean((mean[ok] / se[ok]) ** 2))


def total_z(batches: np.ndarray) -> np.ndarray:
    """t statistic of the per-batch differences summed over the last axis (batches on axis 0)."""
    total = batches.sum(axis=-1)
    return total.mean(axis=0) / (total.std(axis=0, ddof=1) / math.sqrt(total.shape[0]))


def simulate_runs(seed: int) -> list[TankResult]:
    """The module's 16 batches with seeds ``seed`` to ``seed + 15``. The slab tally is 12 mm thick
    (|y| < 6 mm): three times the photons of a 4 mm slab, so that the slab map resolves a quarter-bin
    shift of the annuli at 60 mm (with 4 mm its t statistic was -2.8 to -6.8 over seven seed sets)."""
    tank = Tank(Medium(A, B, HenyeyGreenstein(0.9)), length=184.0)
    grid = TallyGrid(dx=4.0, dz=1.0, dy=12.0, dr=1.0)
    tallies = ("slice", "radial", "radial_track_length")
    return [
        simulate(tank, 250_000, seed=seed + i, tallies=tallies, grid=grid, progress=False)
        for i in range(BATCHES)
    ]


@pytest.fixture(scope="module")
def runs():
    return simulate_runs(40)


def slab_map_z(runs: list[TankResult], shift: float = 0.0) -> np.ndarray:
    """t of the slab tally minus the annulus-averaged radial density mapped onto the slab's bins
    (annuli shifted outward by ``shift`` mm), summed over 2 <= |z| <= 30 mm, at 60 and 120 mm."""
    first = runs[0]
    x, z, grid = first.x, first.z, first.grid
    distances = [60.0, 120.0]
    slab, _ = cross_sections(np.array([r.slice for r in runs]), x, z, distances)
    radial = radial_profiles(
        np.array([r.radial_slice_track_length for r in runs]), x, distances, orders="all"
    )
    lateral = (np.abs(z) >= 2) & (np.abs(z) <= 30)
    weights = slab_weights(grid.r_edges + shift, z, grid.dy)  # on the whole, evenly spaced z axis
    return total_z((slab - radial @ weights.T)[..., lateral])


def test_radial_density_maps_onto_the_slab_within_noise(runs):
    """The slab tally (|y| < 6 mm) equals the annulus-averaged radial density over each slab bin, at
    60 and 120 mm for 2 <= |z| <= 30 mm: |t| < 4 at both. Radial bins shifted by a quarter bin
    (0.25 mm) fail it at 60 mm. Measured over seven seed sets: |t| 0.01-2.23 (60 mm) and 0.05-1.66
    (120 mm); shifted, t = -6.4 to -11.6 at 60 mm (at 120 mm, where the profile is wide, -1.1 to
    +1.4: the shift is not resolved there). (Closer to the entry the profile varies within a 1 mm
    annulus and the piecewise-constant map is not exact.)"""
    assert np.all(np.abs(slab_map_z(runs)) < T_BOUND)
    assert abs(slab_map_z(runs, 0.25)[0]) > T_BOUND


def track_vs_collision_z2(runs: list[TankResult], factor: float = 1.0) -> float:
    """Mean z^2 of track-length minus ``factor`` x collision score over the (order, r < 60, x > 20)
    bins the collision score reaches."""
    first = runs[0]
    past = first.x > 20
    tl = np.array([r.radial_slice_track_length for r in runs])[:, :, :60, past]
    co = np.array([r.radial_slice for r in runs])[:, :, :60, past]
    keep = co.mean(axis=0) > 0
    return mean_z2((tl - factor * co)[:, keep])


def test_track_length_score_agrees_with_collision_score_bin_by_bin(runs):
    """Track-length and collision scores of the filtered event density agree in every (order, r < 60,
    x) bin past 20 mm: mean z^2 < 2.0 (measured 1.10-1.19 over seven seed sets, about 4,000 bins);
    the collision score with its weight scaled by 1.1 fails it (4.2-4.8)."""
    assert track_vs_collision_z2(runs) < Z2_BOUND
    assert track_vs_collision_z2(runs, 1.1) > Z2_BOUND


def variance_ratio(runs: list[TankResult]) -> float:
    """Median over the scattered-order bins r < 20 mm at 60-180 mm of the collision score's variance
    over batches divided by the track-length score's."""
    first = runs[0]
    cols = (first.x > 58) & (first.x < 182)
    tl = np.array([r.radial_slice_track_length for r in runs])[:, 1, :20][..., cols]
    co = np.array([r.radial_slice for r in runs])[:, 1, :20][..., cols]
    v_tl, v_co = tl.var(axis=0, ddof=1), co.var(axis=0, ddof=1)
    both = (v_tl > 0) & (v_co > 0)
    assert both.sum() > 100
    return float(np.median(v_co[both] / v_tl[both]))


def test_track_length_score_has_lower_variance_in_single_bins(runs):
    """Per 4 mm x 1 mm bin (smaller than the 5 mm mean free path along the flight) the track-length
    score's variance over batches is lower than the collision score's: median ratio > 1.2 over the
    scattered-order bins r < 20 mm at 60-180 mm (measured 1.67-1.78 over seven seed sets, about 600
    bins each)."""
    assert variance_ratio(runs) > 1.2


def first_collision_z(runs: list[TankResult], b: float = B) -> float:
    """t of order 0 of the filtered event density integrated over the cross-section minus the closed
    form b exp(-c x) averaged over each 4 mm bin, summed over the bins out to 60 mm."""
    first = runs[0]
    grid = first.grid
    cols = first.x < 60
    area = math.pi * grid.dr**2
    measured = np.array([r.radial_slice_track_length[0, 0, cols] for r in runs]) * area
    lo = np.arange(grid.nx)[cols] * grid.dx
    c = A + B
    expected = b * (np.exp(-c * lo) - np.exp(-c * (lo + grid.dx))) / (c * grid.dx)
    return float(total_z(measured - expected))


def test_first_collisions_follow_the_closed_form(runs):
    """Order 0 of the filtered event density integrated over the cross-section is b exp(-c x) per mm
    (every first collision of a pencil beam lies on the axis; its arrival direction is +x): the summed
    difference from the closed form's bin averages out to 60 mm has |t| < 4. The bins share photons
    (a photon's track crosses every bin before its first collision), so a mean of their z^2 spreads
    far more than for independent bins: it read 0.35-2.86 over seven seed sets against the old bound
    2.0. Measured |t| 0.10-1.17 over the seven; b 3 % high fails it (t = -43 to -62)."""
    assert np.all(np.array([r.radial_slice_track_length[0, 1:] for r in runs]) == 0)
    assert abs(first_collision_z(runs)) < T_BOUND
    assert abs(first_collision_z(runs, 1.03 * B)) > T_BOUND


def test_radial_tallies_need_a_homogeneous_tank_and_the_custom_engine():
    tank = Tank(Medium(A, B), length=10.0, width=10.0, height=10.0, density=DensityGrid(np.ones((2, 2, 2))))
    with pytest.raises(ValueError, match="homogeneous tank"):
        simulate(tank, 10, seed=1, tallies=["radial"], progress=False)
    with pytest.raises(ValueError, match="not implemented by the Mitsuba engine"):
        simulate(
            Tank(Medium(A, B), length=10.0), 10, seed=1, tallies=["radial"], engine="mitsuba", progress=False
        )


def test_slab_weights_refuse_a_z_axis_with_a_gap_or_uneven_spacing():
    """The slab bins' edges are the midpoints of z, so a z axis with a gap (the rows |z| >= 2 mm of a
    1 mm axis gave the |z| = 2 mm bins the edges [0, 2.5] mm) or uneven spacing is refused, naming the
    spacings; the whole axis with rows selected afterwards is what the slab map uses."""
    z = np.arange(-5.0, 6.0)
    gapped = z[np.abs(z) >= 2]
    with pytest.raises(ValueError, match=r"gaps or uneven spacing \(bin spacings 1 to 4 mm\)"):
        slab_weights(np.arange(0.0, 11.0), gapped, 4.0)
    with pytest.raises(ValueError, match="uneven spacing"):
        slab_weights(np.arange(0.0, 11.0), [0.0, 1.0, 3.0], 4.0)
    whole = slab_weights(np.arange(0.0, 11.0), z, 4.0)[np.abs(z) >= 2]
    np.testing.assert_allclose(whole.sum(axis=1), 1.0, atol=1e-6)


@pytest.mark.parametrize(
    ("z", "r_edges", "atol"),
    [
        (np.arange(-6.0, 7.0), np.arange(0.0, 12.0, 0.7), 1e-9),
        (np.arange(-5.5, 6.0), np.arange(0.0, 12.0, 0.7), 1e-9),
        (np.arange(-3.0, 9.0) * 0.5, np.arange(0.0, 12.0, 0.7), 1e-9),
        (np.arange(480.0, 500.0), np.arange(478.0, 501.0, 0.5), 1e-11),
    ],
)
def test_slab_weights_are_the_annulus_areas_inside_each_slab_bin(z, r_edges, atol):
    """Each weight is the area of annulus j inside slab bin i (|y| < dy / 2) over the bin's area, here
    integrated numerically (scipy's quad of the chord) on annuli 0.7 mm wide straddling the bins'
    corners, and 0.5 mm wide at the validation's largest radii (where the circle's two arcsines, taken
    apart, lost 1.1e-9 to rounding: the last case). The half-width taken as dy (a plausible slip) is off
    by up to 0.5."""
    from scipy.integrate import quad

    dy = 4.0
    z_edges = np.concatenate([z - 0.5 * (z[1] - z[0]), [z[-1] + 0.5 * (z[1] - z[0])]])

    def area_inside(radius: float, low: float, high: float, half_y: float) -> float:
        def chord(t: float) -> float:
            return 2.0 * min(half_y, math.sqrt(max(radius**2 - t**2, 0.0)))

        reach = math.sqrt(max(radius**2 - half_y**2, 0.0))  # the kinks: where the chord meets the edges
        kinks = [p for p in (-radius, -reach, reach, radius) if low < p < high]
        return quad(chord, low, high, points=kinks or None, epsabs=1e-13)[0]

    def weights(half_y: float) -> np.ndarray:
        inside = np.array([[area_inside(r, lo, hi, half_y) for r in r_edges] for lo, hi in pairwise(z_edges)])
        return np.diff(inside, axis=1) / (np.diff(z_edges)[:, None] * dy)

    np.testing.assert_allclose(slab_weights(r_edges, z, dy), weights(dy / 2.0), rtol=0, atol=atol)
    assert np.abs(slab_weights(r_edges, z, dy) - weights(dy)).max() > 0.1
