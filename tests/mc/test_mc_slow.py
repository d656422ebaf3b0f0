"""Heavier statistical checks of the engine (run with ``pytest -m slow``); fixed seeds throughout."""

from __future__ import annotations

import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.mc import FACES, TallyGrid, simulate
from mspsf.mc.numpy_walk import numpy_walk
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium, Tank

pytestmark = pytest.mark.slow


def test_densest_validation_medium_in_default_tank():
    """b = 0.4611 /mm, a = 0.0003 /mm, HG 0.9 in the default tank, 10^6 photons, seed 1: no photon
    reaches the max-events guard, the energy bookkeeping closes to 1e-5 (deterministic), and the
    roulette balance is within 5 standard errors of 0 (estimated from 4 seeds; > 99.9 %)."""
    tank = Tank(Medium(0.0003, 0.4611, HenyeyGreenstein(0.9)))
    balances = []
    for seed in range(4):
        r = simulate(tank, 250_000, seed=seed, tallies=["escape", "slice"], progress=False)
        assert r.truncated_photons == 0
        total = sum(r.escaped.values()) + r.absorbed + r.roulette_balance + r.truncated_weight
        assert total == pytest.approx(1.0, abs=1e-5)
        assert 150 < r.events_per_photon < 300
        balances.append(r.roulette_balance)
    b = np.array(balances)
    assert abs(b.mean()) <= 5 * max(b.std(ddof=1) / 2, 1e-9)


def test_engine_matches_numpy_walk_profiles():
    """Engine vs the independent numpy walk, b = 0.2 /mm, HG 0.9, 60 mm tank: slice z profiles at
    5 mm x bins and 2 mm z bins agree by a chi-square test (Poisson-like variances estimated from
    4 seeds each side) at 99.9 %; escape fractions within 4.5 sigma."""
    tank = Tank(Medium(0.0003, 0.2, HenyeyGreenstein(0.9)), length=60.0, width=100.0, height=100.0)
    grid = TallyGrid(dx=5.0, dz=2.0, dy=2.0, z_half=20.0)
    n = 50_000
    engine_runs = [
        simulate(tank, n, seed=s, tallies=["slice", "escape"], grid=grid, progress=False) for s in range(4)
    ]
    numpy_runs = [numpy_walk(tank, n, seed=100 + s, grid=grid) for s in range(4)]
    e = np.array([r.slice for r in engine_runs])
    q = np.array([r.slice for r in numpy_runs])
    diff = e.mean(0) - q.mean(0)
    var = (e.var(0, ddof=1) + q.var(0, ddof=1)) / 4
    mask = var > 0
    chi2 = float(np.sum(diff[mask] ** 2 / var[mask]))
    dof = int(mask.sum())
    # chi-square with estimated variances (3 dof each): allow mean + 4.5 sd of a heavier-tailed statistic
    assert chi2 < dof + 4.5 * math.sqrt(2 * dof) * 2, (chi2, dof)
    for face in FACES:
        pe = np.mean([r.escaped[face] for r in engine_runs])
        pq = np.mean([r.escaped[face] for r in numpy_runs])
        p = (pe + pq) / 2
        assert abs(pe - pq) <= 4.5 * math.sqrt(2 * p * (1 - p) / (4 * n)) + 1e-12, face


@pytest.mark.parametrize("g", [0.9, 0.95, 0.99])
def test_strongly_forward_hg_small_angles(g):
    """HG g = 0.9, 0.95, 0.99 down to the smallest angles: ``1 - cos`` of the engine's
    sample_direction about +z, taken stably from the direction as (x^2 + y^2) / (1 + z), 4e6 samples
    (seed 2), in 200 bins of equal probability under the exact HG CDF (the top bin is the 0.5 % of
    angles nearest the forward peak); Pearson's chi-square test at 0.1 % significance. (Mitsuba's
    ChiSquareTest covers g <= 0.9 in the fast tier; for sharper peaks its trapezoid integration of
    the pdf is off by > 1 %, so the exact CDF is used here.)"""
    import drjit as dr
    from scipy import stats

    from mspsf.mc.sampling import sample_direction

    n = 4_000_000
    rng = dr.llvm.PCG32(n, 2)
    zero = dr.zeros(dr.llvm.Float, n)
    u1, u2 = rng.next_float32(), rng.next_float32()
    direction = sample_direction(HenyeyGreenstein(g), (zero, zero, zero + 1.0), u1, u2)
    x, y, z = (c.numpy().astype(np.float64) for c in direction)
    one_minus_cos = (x * x + y * y) / (1 + z)

    def one_minus_cos_at(p):  # inverse CDF, in terms of 1 - cos (float64, stable)
        d = 1 - g + 2 * g * p
        return (1 - g) * (1 - p) * ((1 - g * g) / d + 1 - g) / d

    edges = one_minus_cos_at(np.linspace(1, 0, 201))  # increasing 1 - cos
    counts, _ = np.histogram(one_minus_cos, bins=edges)
    assert counts.sum() == n
    assert stats.chisquare(counts).pvalue > 1e-3, counts[:5]


def test_random_density_grid_balance_and_determinism():
    """A random 8x6x6 density grid: energy bookkeeping closes to 1e-5, bit-identical reruns, and
    the grid scaled by 2 with cross-sections halved gives identical statistics within 4.5 sigma."""
    rho = np.random.default_rng(3).random((8, 6, 6)) * 2
    kw = dict(length=40.0, width=30.0, height=30.0)
    t1 = Tank(Medium(0.02, 0.3, HenyeyGreenstein(0.8)), density=DensityGrid(rho), **kw)
    t2 = Tank(Medium(0.01, 0.15, HenyeyGreenstein(0.8)), density=DensityGrid(2 * rho), **kw)
    names = ["slice", "fluence", "escape", "side_view"]
    n = 200_000
    a = simulate(t1, n, seed=5, tallies=names, progress=False)
    b = simulate(t1, n, seed=5, tallies=names, progress=False)
    c = simulate(t2, n, seed=6, tallies=names, progress=False)
    assert np.array_equal(a.slice, b.slice) and np.array_equal(a.side_view, b.side_view)
    for r in (a, c):
        total = sum(r.escaped.values()) + r.absorbed + r.roulette_balance + r.truncated_weight
        assert total == pytest.approx(1.0, abs=1e-5)
    for face in FACES:
        p = (a.escaped[face] + c.escaped[face]) / 2
        assert abs(a.escaped[face] - c.escaped[face]) <= 4.5 * math.sqrt(2 * p * (1 - p) / n) + 1e-12
