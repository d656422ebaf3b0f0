"""The radial (order, r, x) tallies against the slab tallies, the collision score and closed forms.

One run of 16 independent batches (seeds 40-55, 2.5e5 photons each, b = 0.2 /mm, HG g = 0.9,
a = 0.0003 /mm, the validation tank) serves every test. Agreement is judged on the per-batch
differences of the two estimators (they share photons, so their errors are correlated): the mean of
z^2 = (mean difference / its standard error)^2 over the bins compared, with t-distributed z on 15
degrees of freedom (E[z^2] = 15/13), must stay below 2.0. Over 30-60 roughly independent bins that
bound is more than 3 standard deviations above its expectation (false-alarm probability < 0.2 %).
Each test also shows that the bound catches a deliberately wrong input.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium, Tank
from mspsf.validate.profiles import cross_sections
from mspsf.validate.radial_profiles import radial_profiles, slab_weights

B, A = 0.2, 0.0003
BATCHES = 16
BOUND = 2.0


def _mean_z2(batches: np.ndarray) -> float:
    mean = batches.mean(axis=0)
    se = batches.std(axis=0, ddof=1) / math.sqrt(batches.shape[0])
    ok = se > 0
    return float(np.mean((mean[ok] / se[ok]) ** 2))


@pytest.fixture(scope="module")
def runs():
    tank = Tank(Medium(A, B, HenyeyGreenstein(0.9)), length=184.0)
    grid = TallyGrid(dx=4.0, dz=1.0, dy=4.0, dr=1.0)
    tallies = ("slice", "radial", "radial_track_length")
    return [
        simulate(tank, 250_000, seed=40 + i, tallies=tallies, grid=grid, progress=False)
        for i in range(BATCHES)
    ]


def test_radial_density_maps_onto_the_slab_within_noise(runs):
    """The slab tally (|y| < 2 mm) equals the annulus-averaged radial density over each slab bin, at
    60 and 120 mm for 2 <= |z| <= 30 mm; radial bins shifted by a quarter bin fail the same bound.
    (Closer to the entry the profile varies within a 1 mm annulus and the piecewise-constant map is
    not exact.)"""
    first = runs[0]
    x, z, grid = first.x, first.z, first.grid
    distances = [60.0, 120.0]
    slab, _ = cross_sections(np.array([r.slice for r in runs]), x, z, distances)
    radial = radial_profiles(
        np.array([r.radial_slice_track_length for r in runs]), x, distances, orders="all"
    )
    lateral = (np.abs(z) >= 2) & (np.abs(z) <= 30)

    def z2(shift: float) -> float:
        weights = slab_weights(grid.r_edges + shift, z[lateral], grid.dy)
        return _mean_z2(slab[..., lateral] - radial @ weights.T)

    assert z2(0.0) < BOUND
    assert z2(0.25) > BOUND


def test_track_length_score_agrees_with_collision_score_bin_by_bin(runs):
    """Track-length and collision scores of the filtered event density agree in every (order, r < 60,
    x) bin past 20 mm; the collision score with its weight scaled by 1.1 fails the bound."""
    first = runs[0]
    past = first.x > 20
    tl = np.array([r.radial_slice_track_length for r in runs])[:, :, :60, past]
    co = np.array([r.radial_slice for r in runs])[:, :, :60, past]
    keep = co.mean(axis=0) > 0
    assert _mean_z2((tl - co)[:, keep]) < BOUND
    assert _mean_z2((tl - 1.1 * co)[:, keep]) > BOUND


def test_track_length_score_has_lower_variance_in_single_bins(runs):
    """Per 4 mm x 1 mm bin (smaller than the 5 mm mean free path along the flight) the track-length
    score's variance over batches is lower than the collision score's: median ratio > 1.2 over the
    scattered-order bins r < 20 mm at 60-180 mm (measured 1.5-1.9)."""
    first = runs[0]
    cols = (first.x > 58) & (first.x < 182)
    tl = np.array([r.radial_slice_track_length for r in runs])[:, 1, :20][..., cols]
    co = np.array([r.radial_slice for r in runs])[:, 1, :20][..., cols]
    v_tl, v_co = tl.var(axis=0, ddof=1), co.var(axis=0, ddof=1)
    both = (v_tl > 0) & (v_co > 0)
    assert both.sum() > 100
    assert np.median(v_co[both] / v_tl[both]) > 1.2


def test_first_collisions_follow_the_closed_form(runs):
    """Order 0 of the filtered event density integrated over the cross-section is b exp(-c x) per mm
    (every first collision of a pencil beam lies on the axis; its arrival direction is +x). Bin
    averages of the closed form over 4 mm bins out to 60 mm; b 3 % high fails the bound."""
    first = runs[0]
    grid = first.grid
    cols = first.x < 60
    area = math.pi * grid.dr**2
    measured = np.array([r.radial_slice_track_length[0, 0, cols] for r in runs]) * area
    lo = np.arange(grid.nx)[cols] * grid.dx
    c = A + B

    def expected(b: float) -> np.ndarray:
        return b * (np.exp(-c * lo) - np.exp(-c * (lo + grid.dx))) / (c * grid.dx)

    assert np.all(np.array([r.radial_slice_track_length[0, 1:] for r in runs]) == 0)
    assert _mean_z2(measured - expected(B)) < BOUND
    assert _mean_z2(measured - expected(1.03 * B)) > BOUND


def test_radial_tallies_need_a_homogeneous_tank_and_the_custom_engine():
    tank = Tank(Medium(A, B), length=10.0, width=10.0, height=10.0, density=DensityGrid(np.ones((2, 2, 2))))
    with pytest.raises(ValueError, match="homogeneous tank"):
        simulate(tank, 10, seed=1, tallies=["radial"], progress=False)
    with pytest.raises(ValueError, match="not implemented by the Mitsuba engine"):
        simulate(
            Tank(Medium(A, B), length=10.0), 10, seed=1, tallies=["radial"], engine="mitsuba", progress=False
        )
