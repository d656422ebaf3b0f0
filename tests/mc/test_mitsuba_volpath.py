"""Spot check of the side view against Mitsuba's stock ``volpath`` integrator (camera-side estimator).

A wide beam (a directional emitter behind an absorbing plate with a hole, unit power) and an
orthographic camera at +y with a cropped film; 8 independent renders (seeds) against 8 seed batches
of the light tracers, compared with :func:`mspsf.mc.mitsuba_compare.compare_batches` (Bonferroni
max |z| and permutation chi-square, each at the 99.9 % confidence level). Lengths in mm.
"""

from __future__ import annotations

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.mc.mitsuba_compare import compare_batches
from mspsf.mc.mitsuba_volpath import volpath_side_view, volpath_side_view_scene
from mspsf.scene import Beam, DensityGrid, HenyeyGreenstein, Medium, Tank

K = 8
GRID = TallyGrid(view_dx=2.0, view_dz=2.0)
CROP = (0, 1, 10, 3)  # all 10 columns, the 3 central rows of the 5 (ix0, iz0, nx, nz)


def _tank(density=None) -> Tank:
    return Tank(
        Medium(0.05, 0.2, HenyeyGreenstein(0.8)),
        length=20.0,
        width=16.0,
        height=12.0,
        beam=Beam(2.0),
        density=density,
    )


def _tracer(tank, engine, seed0, photons):
    views = []
    for i in range(K):
        r = simulate(
            tank, photons, seed=seed0 + i, tallies=["side_view"], grid=GRID, progress=False, engine=engine
        )
        ix0, iz0, nx, nz = CROP
        views.append(r.side_view[iz0 : iz0 + nz, ix0 : ix0 + nx].ravel())
    return np.array(views)


def _volpath(tank, spp):
    return np.array([volpath_side_view(tank, spp, seed, grid=GRID, crop=CROP).ravel() for seed in range(K)])


def _summary(a, b):
    s = compare_batches(a, b, alpha=1e-3)
    return {k: v for k, v in s.items() if not k.startswith("mean")}


def test_volpath_side_view_matches_mitsuba_light_tracer():
    """Homogeneous tank (a = 0.05, b = 0.2 /mm, HG 0.8, 2 mm beam), 2 x 2 mm pixels, 3 central rows:
    volpath (8 renders x 16384 spp) vs the Mitsuba light tracer (8 x 1e5 photons) agree at 99.9 %
    for each of the two tests."""
    tank = _tank()
    a, b = _volpath(tank, 16384), _tracer(tank, "mitsuba", 100, 100_000)
    assert a.shape == b.shape == (K, 30)
    s = _summary(a, b)
    print("volpath vs mitsuba tracer", s)
    assert s["bins"] >= 20 and s["agree"], s


def test_volpath_rejects_pencil_beam_and_bad_crop():
    with pytest.raises(ValueError, match="beam radius"):
        volpath_side_view_scene(Tank(Medium(0.01, 0.1), length=10.0, width=10.0, height=10.0))
    with pytest.raises(ValueError, match="crop"):
        volpath_side_view(_tank(), 4, 0, grid=GRID, crop=(5, 0, 10, 1))


@pytest.mark.slow
def test_volpath_side_view_matches_custom_engine_heterogeneous():
    """Heterogeneous tank (smooth 6^3 grid, rho in [0.4, 1.6]): volpath (8 x 32768 spp) vs the custom
    engine (8 x 2e5 photons), 99.9 % for each test."""
    x, y, z = np.meshgrid(*(np.linspace(-1, 1, 6),) * 3, indexing="ij")
    tank = _tank(DensityGrid(1.0 + 0.6 * np.cos(2.0 * x) * np.cos(y + 0.5) * np.cos(z)))
    a, b = _volpath(tank, 32768), _tracer(tank, "custom", 0, 200_000)
    s = _summary(a, b)
    print("volpath vs custom, heterogeneous", s)
    assert s["bins"] >= 20 and s["agree"], s
