"""Heavier agreement checks of the custom engine and the Mitsuba light tracer (``pytest -m slow``).

The statistic is :func:`mspsf.mc.mitsuba_compare.compare_batches` with K = 8 independent seed
batches per engine; each of its two tests (Bonferroni max |z|, permutation chi-square) is at the
99.9 % confidence level. Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.mc.mitsuba_compare import batch_features, compare_batches
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium, Tank

pytestmark = pytest.mark.slow

ALPHA = 1e-3
K = 8
ALL = ["slice", "fluence", "axis", "escape", "side_view"]


def _runs(tank, engine, seed0, photons, grid, k=K):
    return [
        simulate(tank, photons, seed=seed0 + i, tallies=ALL, grid=grid, progress=False, engine=engine)
        for i in range(k)
    ]


def _summary(a, b, tally):
    s = compare_batches(batch_features(a, tally), batch_features(b, tally), alpha=ALPHA)
    return {k: v for k, v in s.items() if not k.startswith("mean")}


PAPER_GRID = TallyGrid(dx=2.0, dz=1.0, dy=2.0, axis_radius=1.0, view_dx=2.0, view_dz=2.0)


@pytest.fixture(scope="module")
def paper_like():
    """The paper's medium (a = 0.0003 /mm, HG g = 0.9) at b = 0.2 /mm in a 60 mm cube, pencil beam."""
    tank = Tank(Medium(0.0003, 0.2, HenyeyGreenstein(0.9)), length=60.0, width=60.0, height=60.0)
    return (
        tank,
        _runs(tank, "custom", 0, 100_000, PAPER_GRID),
        _runs(tank, "mitsuba", 1000, 100_000, PAPER_GRID),
    )


@pytest.mark.parametrize("tally", ALL)
def test_paper_medium_pencil_beam_agrees(paper_like, tally):
    """Pencil beam (the Mitsuba emitter: a 1e-3 mm disk) into the paper's medium at b = 0.2 /mm,
    8 x 1e5 photons per engine: every tally agrees, the side view included (99.9 % for each test)."""
    _, custom, mitsuba = paper_like
    s = _summary(custom, mitsuba, tally)
    print(tally, s)
    assert s["bins"] >= 5 and s["agree"], s


@pytest.mark.parametrize("tally", ["slice", "side_view"])
def test_paper_medium_wrong_g_detected(paper_like, tally):
    """g = 0.85 instead of 0.9 in the Mitsuba run: the slice and the side view disagree (permutation
    chi-square p < 1e-3, i.e. rejected at 99.9 %)."""
    _tank, custom, _ = paper_like
    wrong_tank = Tank(Medium(0.0003, 0.2, HenyeyGreenstein(0.85)), length=60.0, width=60.0, height=60.0)
    wrong = _runs(wrong_tank, "mitsuba", 3000, 100_000, PAPER_GRID)
    s = _summary(custom, wrong, tally)
    print("wrong g", tally, s)
    assert s["p_perm"] < ALPHA, s


def test_heterogeneous_side_view_ratio_tracking_agrees():
    """Side view through a heterogeneous tank (a smooth 8^3 grid, rho in [0.3, 1.7]): the custom engine's
    exact voxel transmittance vs the Mitsuba tracer's ratio tracking with ``sample_interaction``,
    8 x 1e5 photons per engine; slice, fluence and escape too (99.9 % for each test)."""
    x, y, z = np.meshgrid(*(np.linspace(-1, 1, 8),) * 3, indexing="ij")
    rho = 1.0 + 0.7 * np.sin(2.0 * x + 1.0) * np.cos(1.5 * y) * np.cos(z)
    tank = Tank(
        Medium(0.01, 0.15, HenyeyGreenstein(0.8)),
        length=40.0,
        width=30.0,
        height=30.0,
        density=DensityGrid(rho),
    )
    grid = TallyGrid(dx=2.0, dz=2.0, view_dx=2.0, view_dz=2.0)
    custom = _runs(tank, "custom", 0, 100_000, grid)
    mitsuba = _runs(tank, "mitsuba", 1000, 100_000, grid)
    for tally in ("side_view", "slice", "fluence", "escape"):
        s = _summary(custom, mitsuba, tally)
        print(tally, s)
        assert s["bins"] >= 5 and s["agree"], (tally, s)
