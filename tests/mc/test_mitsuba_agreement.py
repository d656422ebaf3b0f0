"""Agreement of the two independent Monte Carlo references: the custom engine and the Mitsuba light tracer.

Both engines run the same tank in K = 8 independent seed batches each; the statistic is
:func:`mspsf.mc.mitsuba_compare.compare_batches` (per-bin z-scores of Student's t with the pooled
batch-to-batch variance over the bins with enough counts, max |z| against a Bonferroni bound, and a
permutation chi-square), each of its two tests at the 99.9 % confidence level. The same statistic applied to a
deliberately wrong medium (g changed by 0.05 in the Mitsuba run) must fail. Lengths in mm,
coefficients in 1/mm.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.mc.mitsuba_compare import batch_features, compare_batches
from mspsf.scene import Beam, DensityGrid, HenyeyGreenstein, Medium, Tank

ALPHA = 1e-3  # 99.9 % confidence for each test
K = 8  # seed batches per engine
PHOTONS = 40_000  # per batch
GRID = TallyGrid(dx=1.0, dz=1.0, dy=2.0, axis_radius=1.0)
TALLIES = ["slice", "fluence", "axis", "escape"]


def _tank(g: float = 0.8, hetero: bool = False) -> Tank:
    density = None
    if hetero:
        rng = np.random.default_rng(20041)
        density = DensityGrid(0.25 + rng.random((6, 5, 4)))  # rho in [0.25, 1.25): delta tracking matters
    return Tank(
        Medium(0.02, 0.3, HenyeyGreenstein(g)),
        length=20.0,
        width=16.0,
        height=16.0,
        beam=Beam(0.5),
        density=density,
    )


def _batches(tank: Tank, engine: str, seed0: int, k: int = K, photons: int = PHOTONS) -> list:
    return [
        simulate(tank, photons, seed=seed0 + i, tallies=TALLIES, grid=GRID, progress=False, engine=engine)
        for i in range(k)
    ]


def _features(results: list, name: str) -> np.ndarray:
    return batch_features(results, name)


def compare(a: np.ndarray, b: np.ndarray) -> dict:
    """compare_batches at 99.9 %, without the per-bin means (for printing)."""
    summary = compare_batches(a, b, alpha=ALPHA)
    return {k: v for k, v in summary.items() if not k.startswith("mean")}


def _assert_agree(summary: dict) -> None:
    assert summary["bins"] >= 5, summary
    assert summary["max_abs_z"] < summary["z_bound"], summary
    assert summary["p_perm"] > ALPHA, summary


@pytest.fixture(scope="module")
def homogeneous_runs():
    tank = _tank()
    return _batches(tank, "custom", 0), _batches(tank, "mitsuba", 1000)


@pytest.mark.parametrize("tally", ["fluence", "slice", "axis", "escape"])
def test_homogeneous_tank_engines_agree(homogeneous_runs, tally):
    """Homogeneous 20 x 16 x 16 mm tank (a = 0.02, b = 0.3 /mm, HG g = 0.8, 0.5 mm beam), 8 x 4e4 photons
    per engine: the laser-plane fluence (scattered and uncollided), the slice (max_angle 5 deg), the
    axis fluence and the escape/absorbed fractions agree. Confidence 99.9 % for each of the two tests
    (Bonferroni max |z|, permutation chi-square)."""
    custom, mitsuba = homogeneous_runs
    summary = compare(_features(custom, tally), _features(mitsuba, tally))
    print(tally, summary)
    _assert_agree(summary)


def test_homogeneous_escape_fractions_close(homogeneous_runs):
    """The pooled escape fractions of both engines (3.2e5 photons each) differ by less than 4.5 combined
    standard errors from the batch variances per face (per-face confidence > 99.99 %, family-wise
    > 99.9 % over 7 quantities)."""
    custom, mitsuba = homogeneous_runs
    a, b = _features(custom, "escape"), _features(mitsuba, "escape")
    se = np.sqrt(a.var(axis=0, ddof=1) / len(a) + b.var(axis=0, ddof=1) / len(b))
    z = (a.mean(axis=0) - b.mean(axis=0)) / se
    print("escape custom", a.mean(axis=0), "mitsuba", b.mean(axis=0), "z", z)
    assert np.all(np.abs(z) < 4.5), z


@pytest.fixture(scope="module")
def heterogeneous_runs():
    tank = _tank(hetero=True)
    return _batches(tank, "custom", 0), _batches(tank, "mitsuba", 1000)


@pytest.mark.parametrize("tally", ["fluence", "slice", "escape"])
def test_heterogeneous_tank_engines_agree(heterogeneous_runs, tally):
    """Heterogeneous tank (the same medium as cross-sections, a 6 x 5 x 4 density grid with rho in
    [0.25, 1.25)): delta tracking with the custom engine's voxel lookup vs Mitsuba's nearest-voxel
    ``gridvolume`` and ``sample_interaction``; 8 x 4e4 photons per engine. Confidence 99.9 % for
    each of the two tests."""
    custom, mitsuba = heterogeneous_runs
    summary = compare(_features(custom, tally), _features(mitsuba, tally))
    print(tally, summary)
    _assert_agree(summary)


def test_wrong_g_is_detected(homogeneous_runs):
    """A deliberately wrong medium (HG g = 0.85 instead of 0.8 in the Mitsuba run) fails the same
    statistic: the permutation chi-square of the laser-plane fluence has p < 1e-3 (a disagreement at
    the 99.9 % confidence level) and max |z| exceeds the Bonferroni bound."""
    custom, _ = homogeneous_runs
    wrong = _batches(_tank(g=0.85), "mitsuba", 2000)
    summary = compare(_features(custom, "fluence"), _features(wrong, "fluence"))
    print("wrong g", summary)
    assert summary["p_perm"] < ALPHA, summary
    assert summary["max_abs_z"] > summary["z_bound"], summary


def test_compare_statistic_calibrated_on_one_engine():
    """Control of the statistic itself: two disjoint seed sets of the SAME engine (custom) are not
    flagged (99.9 % confidence for each test)."""
    tank = _tank()
    a = _features(_batches(tank, "custom", 500, photons=20_000), "fluence")
    b = _features(_batches(tank, "custom", 600, photons=20_000), "fluence")
    summary = compare(a, b)
    print("same engine", summary)
    _assert_agree(summary)
    assert math.isfinite(summary["chi2_dof"])
