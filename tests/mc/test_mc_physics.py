"""Physics of the engine against closed forms: first flights, first collisions, energy, side view.

All runs use fixed seeds and small tanks. Each test states its confidence level: bin-wise z-tests
use |z| < 4.5 for every bin (per-bin false-alarm probability 7e-6, family-wise below 1e-3 for the
bins tested).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, TruncationWarning, simulate
from mspsf.scene import DensityGrid, HenyeyGreenstein, Isotropic, Medium, Tank

Z = 4.5


def _binned_exp(c: float, edges: np.ndarray) -> np.ndarray:
    """Bin averages of exp(-c x) over the bins with these edges."""
    lo, hi = edges[:-1], edges[1:]
    return (np.exp(-c * lo) - np.exp(-c * hi)) / (c * (hi - lo))


def test_uncollided_axis_tally_follows_beer_lambert():
    """Uncollided axial fluence of a pencil beam = exp(-c x) / (pi r^2): collision estimator, binomial
    errors per 2 mm bin, |z| < 4.5 in all 20 bins (confidence > 99.9 %), 2e5 photons, seed 11."""
    a, b = 0.01, 0.04
    c = a + b
    tank = Tank(Medium(a, b, HenyeyGreenstein(0.9)), length=40.0, width=20.0, height=20.0)
    grid = TallyGrid(dx=2.0, axis_radius=0.5)
    n = 200_000
    r = simulate(tank, n, seed=11, tallies=["axis"], grid=grid, progress=False)
    edges = np.arange(21) * 2.0
    expected = _binned_exp(c, edges) / (math.pi * 0.5**2)
    # Each first collision in a bin adds 1/c; count ~ Binomial(n, p_bin).
    p = np.exp(-c * edges[:-1]) - np.exp(-c * edges[1:])
    sigma = np.sqrt(n * p * (1 - p)) / (c * n * math.pi * 0.5**2 * 2.0)
    zscores = (r.axis_uncollided - expected) / sigma
    assert np.all(np.abs(zscores) < Z), zscores
    assert np.all(r.axis >= r.axis_uncollided)


def test_first_collision_density_in_thin_tank():
    """First-collision (scattered-weight) density b exp(-c x) per mm along the beam, in an optically
    thin tank (c L = 0.1): the slice tally with max_angle = 0.1 deg keeps only photons arriving along
    +x, i.e. first collisions (a scattered photon lands within 0.1 deg with probability < 2e-4).
    Integrated over the plane; |z| < 4.5 in all 10 bins (confidence > 99.9 %), 2e5 photons, seed 5."""
    a, b = 0.0005, 0.0045
    c = a + b
    tank = Tank(Medium(a, b, Isotropic()), length=20.0, width=10.0, height=10.0)
    grid = TallyGrid(dx=2.0, dz=1.0, dy=1.0)
    n = 200_000
    r = simulate(tank, n, seed=5, tallies=["slice"], max_angle=0.1, grid=grid, progress=False)
    per_mm = r.slice.sum(axis=0) * grid.dz * grid.dy  # scattered weight per launched photon per mm
    edges = np.arange(11) * 2.0
    expected = b * _binned_exp(c, edges)
    p = np.exp(-c * edges[:-1]) - np.exp(-c * edges[1:])  # first collision in the bin
    sigma = (b / c) * np.sqrt(n * p * (1 - p)) / (n * 2.0)
    zscores = (per_mm - expected) / sigma
    assert np.all(np.abs(zscores) < Z), zscores
    # The uncollided slice is all in the centre z bin (pencil beam).
    centre = r.slice.shape[0] // 2
    assert r.slice[centre].sum() == pytest.approx(r.slice.sum(), rel=1e-3)


def test_energy_balance_exact_without_roulette():
    """roulette = 0: escaped + absorbed + truncated weight = 1 to float32 rounding (1e-5), and the
    roulette balance is exactly 0 (deterministic bookkeeping, no statistics involved)."""
    tank = Tank(Medium(0.05, 0.2, HenyeyGreenstein(0.5)), length=20.0, width=20.0, height=20.0)
    r = simulate(tank, 50_000, seed=2, tallies=["escape"], roulette=0.0, progress=False)
    total = sum(r.escaped.values()) + r.absorbed + r.truncated_weight
    assert total == pytest.approx(1.0, abs=1e-5)
    assert r.roulette_balance == 0.0
    assert r.truncated_photons == 0


def test_energy_balance_with_roulette():
    """With roulette (albedo 0.5, threshold 0.2, so nearly every photon plays): the bookkeeping closes
    to rounding including the roulette balance; without it, escaped + absorbed = 1 within statistical
    error: the mean roulette balance over 8 seeds is 0 by a t-test at 99.9 % (|t| < 5.41, 7 dof)."""
    tank = Tank(Medium(0.2, 0.2, HenyeyGreenstein(0.7)), length=20.0, width=20.0, height=20.0)
    balances = []
    for seed in range(8):
        r = simulate(tank, 20_000, seed=seed, tallies=["escape"], roulette=0.2, progress=False)
        total = sum(r.escaped.values()) + r.absorbed + r.roulette_balance + r.truncated_weight
        assert total == pytest.approx(1.0, abs=1e-5)
        balances.append(r.roulette_balance)
    balances = np.array(balances)
    assert np.any(balances != 0)
    t = balances.mean() / (balances.std(ddof=1) / math.sqrt(len(balances)))
    assert abs(t) < 5.41, (balances, t)


def test_same_seed_identical_different_seed_compatible():
    """Same seed: bit-identical tallies (integer accumulation), also with another lane count.
    Different seeds: every escape fraction
    and the absorbed fraction agree within 4.5 sigma (per-photon values in [0, 1], so the variance is
    at most p (1 - p) / N; confidence > 99.9 %), and the slice tallies differ."""
    tank = Tank(Medium(0.02, 0.3, HenyeyGreenstein(0.8)), length=20.0, width=16.0, height=16.0)
    kw = dict(tallies=["slice", "fluence", "axis", "escape", "side_view"], progress=False, batch_size=30_000)
    n = 60_000  # two batches
    r1 = simulate(tank, n, seed=7, **kw)
    r2 = simulate(tank, n, seed=7, **kw)
    r3 = simulate(tank, n, seed=8, **kw)
    for name in ("slice", "axis", "side_view"):
        assert np.array_equal(getattr(r1, name), getattr(r2, name))
    assert np.array_equal(r1.fluence.scattered, r2.fluence.scattered)
    assert r1.escaped == r2.escaped and r1.absorbed == r2.absorbed and r1.events == r2.events
    assert not np.array_equal(r1.slice, r3.slice)
    # Photons are seeded by their index in the batch and tallies are integer sums, so the result
    # does not depend on how many lanes (or CPU threads) walk them.
    r4 = simulate(tank, n, seed=7, lanes=777, **kw)
    assert np.array_equal(r1.slice, r4.slice) and np.array_equal(r1.side_view, r4.side_view)
    assert r1.escaped == r4.escaped and r1.events == r4.events
    for key in r1.escaped:
        p1, p3 = r1.escaped[key], r3.escaped[key]
        p = (p1 + p3) / 2
        assert abs(p1 - p3) <= Z * math.sqrt(2 * p * (1 - p) / n) + 1e-12, key
    p = (r1.absorbed + r3.absorbed) / 2
    assert abs(r1.absorbed - r3.absorbed) <= Z * math.sqrt(2 * p * (1 - p) / n)


def test_no_absorption_terminates_and_guard_reports_truncation():
    """a = 0: every photon ends by escaping (weight conserved to rounding); a tiny max_events guard
    truncates photons, which are counted, weighed and warned about, and the balance still closes."""
    tank = Tank(Medium(0.0, 0.5, HenyeyGreenstein(0.9)), length=10.0, width=10.0, height=10.0)
    r = simulate(tank, 20_000, seed=1, tallies=["escape"], progress=False)
    assert r.truncated_photons == 0
    assert sum(r.escaped.values()) == pytest.approx(1.0, abs=1e-6)
    assert r.absorbed == 0.0 and r.events > 0
    with pytest.warns(TruncationWarning, match="max_events"):
        t = simulate(tank, 20_000, seed=1, tallies=["escape"], max_events=3, progress=False)
    assert 0 < t.truncated_photons <= 20_000
    assert t.truncated_weight == pytest.approx(t.truncated_photons / 20_000, rel=1e-6)
    assert sum(t.escaped.values()) + t.truncated_weight == pytest.approx(1.0, abs=1e-6)
    assert t.events <= 3 * 20_000
    ds = t.to_dataset()
    assert int(ds["truncated_photons"]) == t.truncated_photons


def test_no_scattering_gives_zero_events_and_no_nan():
    """b = 0: no scattering events, empty scattered tallies, transmission exp(-a L) within 4.5 sigma
    (binomial, 10^4 photons), and no NaN anywhere in the dataset."""
    a, length = 0.02, 20.0
    tank = Tank(Medium(a, 0.0), length=length, width=10.0, height=10.0)
    names = ["slice", "fluence", "axis", "escape", "side_view"]
    r = simulate(tank, 10_000, seed=4, tallies=names, progress=False)
    assert r.events == 0 and r.events_per_photon == 0.0
    assert not r.slice.any() and not r.fluence.scattered.any() and not r.side_view.any()
    p = math.exp(-a * length)
    assert abs(r.escaped["x+"] - p) < Z * math.sqrt(p * (1 - p) / 10_000)
    assert r.escaped["x+"] + r.absorbed == pytest.approx(1.0, abs=1e-6)
    ds = r.to_dataset()
    assert not any(np.isnan(ds[v].values).any() for v in ds.data_vars)
    # Vacuum: every photon leaves through x+.
    v = simulate(
        Tank(Medium(0.0, 0.0), length=5.0, width=5.0, height=5.0), 100, seed=0, tallies=names, progress=False
    )
    assert v.escaped["x+"] == 1.0 and v.events == 0 and not v.fluence.uncollided.any()


def test_constant_density_grid_matches_homogeneous():
    """Delta tracking in a grid filled with 2.0 (cross-sections halved) vs the homogeneous medium:
    escape fractions within 4.5 sigma (two independent runs, variance <= 2 p (1 - p) / N), the slice
    sum, the side-view sum and events per photon within 3 % (> 99.9 % for 10^5 photons)."""
    kw = dict(length=20.0, width=20.0, height=20.0)
    homogeneous = Tank(Medium(0.01, 0.3, HenyeyGreenstein(0.8)), **kw)
    grid = Tank(
        Medium(0.005, 0.15, HenyeyGreenstein(0.8)), density=DensityGrid(np.full((4, 3, 5), 2.0)), **kw
    )
    n = 100_000
    names = ["slice", "escape", "side_view"]
    rh = simulate(homogeneous, n, seed=21, tallies=names, progress=False)
    rg = simulate(grid, n, seed=22, tallies=names, progress=False)
    assert rg.side_view.sum() == pytest.approx(rh.side_view.sum(), rel=0.03)
    for key in rh.escaped:
        p = (rh.escaped[key] + rg.escaped[key]) / 2
        assert abs(rh.escaped[key] - rg.escaped[key]) <= Z * math.sqrt(2 * p * (1 - p) / n) + 1e-12, key
    assert rg.slice.sum() == pytest.approx(rh.slice.sum(), rel=0.03)
    assert rg.events_per_photon == pytest.approx(rh.events_per_photon, rel=0.03)


def test_layered_density_uncollided_transmission():
    """Delta tracking through a grid varying along x (rho = 0, 1, 3, 0.5 in four layers): the
    uncollided axial fluence follows exp(-C_ext int rho dx) exactly; |z| < 4.5 in all bins
    (confidence > 99.9 %), 2e5 photons, seed 9."""
    rho = np.array([0.0, 1.0, 3.0, 0.5])
    values = np.broadcast_to(rho[:, None, None], (4, 2, 3)).copy()
    a, b = 0.01, 0.03
    c = a + b
    tank = Tank(Medium(a, b), length=40.0, width=10.0, height=10.0, density=DensityGrid(values))
    n = 200_000
    grid = TallyGrid(dx=2.0, axis_radius=0.5)
    r = simulate(tank, n, seed=9, tallies=["axis", "escape"], grid=grid, progress=False)
    depth = np.concatenate([[0.0], np.cumsum(np.repeat(rho, 5) * 2.0)]) * c  # at the bin edges
    c_major = c * rho.max()
    # The estimator adds w / c_major at every tentative collision; along the uncollided ray these are
    # Poisson with rate c_major, so the mean is the bin-averaged transmittance (1/dx) int exp(-tau) dx.
    mu = np.repeat(rho, 5) * c
    safe = np.where(mu > 0, mu, 1.0)
    mean_t = np.where(mu > 0, (np.exp(-depth[:-1]) - np.exp(-depth[1:])) / (safe * 2.0), np.exp(-depth[:-1]))
    expected = mean_t / (math.pi * 0.5**2)
    # tentative collisions in a bin: at most Poisson(n c_major dx mean_t) (a bound on the variance)
    sigma = np.sqrt(n * c_major * 2.0 * mean_t) / (c_major * n * math.pi * 0.5**2 * 2.0)
    zscores = (r.axis_uncollided - expected) / sigma
    assert np.all(np.abs(zscores) < Z), zscores
    assert r.escaped["x+"] >= math.exp(-depth[-1]) * 0.99


def test_side_view_single_scattering():
    """Side view of an optically thin tank (c L = 0.06, isotropic): the image summed over rows equals
    single scattering b exp(-c x) p(90 deg) exp(-c W/2) (1/(mm sr) per unit power) within 4 % plus the
    multiple-scattering excess (< 3 % for these depths); 2e5 photons, seed 13 (confidence > 99.9 %)."""
    a, b = 0.001, 0.002
    c = a + b
    width = 20.0
    tank = Tank(Medium(a, b, Isotropic()), length=20.0, width=width, height=10.0)
    grid = TallyGrid(view_dx=4.0, view_dz=1.0)
    r = simulate(tank, 200_000, seed=13, tallies=["side_view"], grid=grid, progress=False)
    column = r.side_view.sum(axis=0) * grid.view_dz
    edges = np.arange(6) * 4.0
    expected = b * _binned_exp(c, edges) / (4 * math.pi) * math.exp(-c * width / 2)
    np.testing.assert_allclose(column, expected, rtol=0.05)


def test_side_view_transmittance_through_layers_in_y():
    """Side view through a grid varying along y (rho = 1, 1, 2, 3 in four layers; the beam runs in
    the rho = 2 layer): single scattering 2 C_sca exp(-2 C_ext x) p(90 deg) exp(-C_ext (2 + 3) W/4)
    per mm, within 5 % (thin medium, c L <= 0.06; 2e5 photons, seed 17, confidence > 99.9 %)."""
    a, b = 0.0005, 0.001
    width = 20.0
    values = np.broadcast_to(np.array([1.0, 1.0, 2.0, 3.0])[None, :, None], (2, 4, 3)).copy()
    tank = Tank(Medium(a, b, Isotropic()), length=20.0, width=width, height=10.0, density=DensityGrid(values))
    grid = TallyGrid(view_dx=4.0, view_dz=1.0)
    r = simulate(tank, 200_000, seed=17, tallies=["side_view"], grid=grid, progress=False)
    column = r.side_view.sum(axis=0) * grid.view_dz
    c = a + b
    edges = np.arange(6) * 4.0
    expected = 2 * b * _binned_exp(2 * c, edges) / (4 * math.pi) * math.exp(-c * (2 + 3) * width / 4)
    np.testing.assert_allclose(column, expected, rtol=0.05)


@pytest.mark.filterwarnings("ignore::mspsf.mc.TruncationWarning")  # only-b-large: 1.5 % hit max_events
def test_huge_density_grid_absorbs_like_the_scaled_homogeneous_medium():
    """A grid of 1e30 scales a and b alike (they are cross-sections): the albedo stays b / c, so the
    tank absorbs what a homogeneous one with a and b times 1e30 absorbs (about 30 %, the rest leaves
    through the entry face), not what one with only b large does (about 0 %). Escape and absorbed
    fractions, 3 seed batches of 4000 photons each, :func:`compare_batches` at 99.9 % (issue 14, item 12)."""
    from mspsf.mc.mitsuba_compare import batch_features, compare_batches
    from mspsf.scene import DensityGrid

    def batches(tank, seed0):
        return batch_features(
            [simulate(tank, 4000, seed=seed0 + i, tallies=["escape"], progress=False) for i in range(3)],
            "escape",
        )

    phase = HenyeyGreenstein(0.9)
    grid = Tank(Medium(0.0003, 0.2, phase), 20.0, 20.0, 20.0, density=DensityGrid(np.full((2, 2, 2), 1e30)))
    scaled = Tank(Medium(0.0003e30, 0.2e30, phase), 20.0, 20.0, 20.0)
    a, b = batches(grid, 0), batches(scaled, 10)
    assert 0.25 < a[:, -1].mean() < 0.35
    assert compare_batches(a, b)["agree"]
    only_b = batches(Tank(Medium(0.0003, 2e5, phase), 20.0, 20.0, 20.0), 20)
    assert only_b[:, -1].mean() < 0.01
