"""The side view in single scattering against its closed form: the custom tracer and volpath.

An orthographic camera at +y looking along -y sees, in single scattering, the beam (uniform disk of
radius R, unit power, along +x) attenuated to x by ``exp(-c x)``, scattered towards +y with
``b p_HG(90 deg)`` (an orthographic camera sees every point at exactly 90 degrees to the beam) and
attenuated out to the ``y = width / 2`` wall by ``exp(-c (width / 2 - y))``. Averaged over a pixel
[x0, x1] x [z0, z1] (1/(mm^2 sr) per unit launched power):

    L = b p(90) / (pi R^2) * (e^{-c x0} - e^{-c x1}) / (c dx) * (1 / dz) *
        integral_{z0}^{z1} dz integral_{|y| < sqrt(R^2 - z^2)} dy e^{-c (width/2 - y)}

(the cross-section integral by :func:`scipy.integrate.dblquad`). Once-scattered light only: the
custom engine and the Mitsuba light tracer stopped after their first scattering event
(``max_events=1``: the side view scores that event before the guard stops the photon) and volpath
with ``max_depth = 2`` (a camera vertex and a light connection). Pixels outside the beam's
projection see nothing in single scattering and must be exactly 0.

The checks, on K = 16 independent batches (tracer) or renders (volpath): per beam pixel the t score
of the batch mean against the closed form (standard error from the batch-to-batch spread) below the
Bonferroni bound of Student's t with K - 1 degrees of freedom (family-wise 99.9 %), and the beam
pixels' total within 1 % of the closed form's (the test also requires the total's standard error
below 0.25 %, so the bound is at least 4 standard errors). The same estimates against the closed
form of a wrong medium (g 0.89 instead of 0.9, or b 5 % high) must fail both. Lengths in mm,
coefficients in 1/mm.

Measured on the test's seeds and five bases drawn at random (922430706, 43976080, 3895154, 235665216,
325495039; ``studies/side_view_test_seeds.py``), all three estimators: max |t| 1.40-4.24 against the
bound 5.73, the total 0.9967-1.0015 of the closed form's; against g 0.89, max |t| 40-84 and totals
0.897-0.902; against b 5 % high, max |t| 9.7-31 and totals 1.022-1.027.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import integrate, stats

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.mc.mitsuba_volpath import volpath_side_view
from mspsf.mc.run_args import TruncationWarning
from mspsf.scene import Beam, HenyeyGreenstein, Medium, Tank

ALPHA = 1e-3  # family-wise, per check
K = 16  # independent batches / renders
TOTAL_BOUND = 0.01  # relative
GRID = TallyGrid(view_dx=2.0, view_dz=2.0)


def _tank(scattering: float = 0.2, g: float = 0.9) -> Tank:
    """A short tank and a wide beam: volpath's light connections then rarely stop in the medium."""
    return Tank(
        Medium(0.02, scattering, HenyeyGreenstein(g)), length=10.0, width=10.0, height=14.0, beam=Beam(4.0)
    )


def closed_form_side_view(tank: Tank, grid: TallyGrid) -> np.ndarray:
    """Once-scattered side-view radiance (view_z, view_x), 1/(mm^2 sr) per unit beam power."""
    g_ = grid.resolve(tank)
    medium = tank.medium
    c, b, g, r = medium.extinction, medium.scattering, medium.phase.g, tank.beam.radius
    p90 = (1 - g * g) / (4 * math.pi * (1 + g * g) ** 1.5)  # HG at cos = 0, 1/sr
    x0 = np.arange(g_.nvx) * g_.view_dx
    along = (np.exp(-c * x0) - np.exp(-c * (x0 + g_.view_dx))) / (c * g_.view_dx)
    across = np.zeros(g_.nvz)
    for i in range(g_.nvz):
        z0 = max(g_.view_z0 + i * g_.view_dz, -r)
        z1 = min(g_.view_z0 + (i + 1) * g_.view_dz, r)
        if z1 > z0:
            chord = integrate.dblquad(
                lambda y, z: math.exp(-c * (tank.width / 2 - y)),
                z0,
                z1,
                lambda z: -math.sqrt(max(r * r - z * z, 0.0)),
                lambda z: math.sqrt(max(r * r - z * z, 0.0)),
                epsabs=0.0,
                epsrel=1e-10,
            )[0]
            across[i] = chord / g_.view_dz
    return b * p90 / (math.pi * r * r) * across[:, None] * along[None, :]


def _check(estimates: np.ndarray, expected: np.ndarray) -> dict:
    """Pixel z scores and the total of the beam pixels of K estimates (K, view_z, view_x)."""
    beam = expected > 0
    mean = estimates.mean(axis=0)
    se = estimates.std(axis=0, ddof=1) / math.sqrt(len(estimates))
    z = (mean[beam] - expected[beam]) / se[beam]
    totals = estimates[:, beam].sum(axis=1)
    return {
        "outside_zero": bool(np.all(estimates[:, ~beam] == 0)),
        "max_abs_z": float(np.abs(z).max()),
        "z_bound": float(stats.t.isf(ALPHA / (2 * z.size), len(estimates) - 1)),
        "total_ratio": float(totals.mean() / expected[beam].sum()),
        "total_rel_se": float(totals.std(ddof=1) / math.sqrt(len(totals)) / totals.mean()),
    }


def _agrees(s: dict) -> bool:
    return s["max_abs_z"] < s["z_bound"] and abs(s["total_ratio"] - 1) < TOTAL_BOUND


def _tracer_views(engine: str, base: int = 0) -> np.ndarray:
    views = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TruncationWarning)  # every photon stops after one event, by design
        for seed in range(base, base + K):
            r = simulate(
                _tank(),
                200_000,
                seed,
                tallies=["side_view"],
                grid=GRID,
                progress=False,
                max_events=1,
                engine=engine,
            )
            views.append(r.side_view)
    return np.array(views)


def single_scatter_views(base: int = 0) -> dict[str, np.ndarray]:
    """K estimates (K, view_z, view_x) of each estimator, once-scattered light only, seeds ``base`` to
    ``base + K - 1``."""
    return {
        "custom": _tracer_views("custom", base),
        "mitsuba": _tracer_views("mitsuba", base),
        "volpath": np.array(
            [volpath_side_view(_tank(), 8192, seed, grid=GRID, max_depth=2) for seed in range(base, base + K)]
        ),
    }


@pytest.fixture(scope="module", name="single_scatter_views")
def views_at_the_tests_seeds() -> dict[str, np.ndarray]:
    return single_scatter_views(0)


ESTIMATORS = ["custom", "mitsuba", "volpath"]


@pytest.mark.parametrize("estimator", ESTIMATORS)
def test_single_scatter_side_view_matches_closed_form(estimator, single_scatter_views):
    """a = 0.02, b = 0.2 /mm, HG 0.9, 10 x 10 x 14 mm tank, 4 mm beam radius, 2 mm pixels (5 x 7, the
    top and bottom rows outside the beam); K = 16 batches of 2e5 photons (the custom and the Mitsuba
    light tracer, ``max_events=1``) or renders of 8192 spp (volpath, ``max_depth=2``)."""
    s = _check(single_scatter_views[estimator], closed_form_side_view(_tank(), GRID))
    print(estimator, s)
    assert s["outside_zero"], s
    assert s["total_rel_se"] < TOTAL_BOUND / 4, s
    assert _agrees(s), s


@pytest.mark.parametrize("wrong", [{"g": 0.89}, {"scattering": 0.21}], ids=["g0.89", "b+5%"])
@pytest.mark.parametrize("estimator", ESTIMATORS)
def test_single_scatter_check_rejects_wrong_medium(estimator, wrong, single_scatter_views):
    """The same estimates against the closed form of a medium with g 0.89 or b 5 % high: both checks fail."""
    s = _check(single_scatter_views[estimator], closed_form_side_view(_tank(**wrong), GRID))
    print(estimator, wrong, s)
    assert s["max_abs_z"] > s["z_bound"] and abs(s["total_ratio"] - 1) > TOTAL_BOUND, s
