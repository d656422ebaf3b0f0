"""Phase-function samplers of the engine, checked against their pdfs with Mitsuba 3's chi-square test.

Each test feeds the engine's own ``sample_direction`` (the function its kernel calls at every
scattering event) to ``mitsuba.chi2.ChiSquareTest`` over a ``SphericalDomain`` and compares with the
density of :mod:`mspsf.scene` (numpy, independent of the engine). Pearson's test rejects at the
1 % significance level (Sidak-corrected over the cells), fixed seeds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import mspsf  # noqa: F401  (points Dr.Jit at a usable libLLVM before drjit is imported)
from mspsf.scene import HenyeyGreenstein, Isotropic

mi = pytest.importorskip("mitsuba")
dr = pytest.importorskip("drjit")


@pytest.fixture(scope="module", autouse=True)
def _variant():
    mi.set_variant("llvm_ad_mono")
    from mitsuba import chi2  # noqa: F401


def _run_chi2(phase, incoming, seed=0, ires=16):
    from mitsuba.chi2 import ChiSquareTest, SphericalDomain

    from mspsf.mc.sampling import sample_direction

    d = np.asarray(incoming, dtype=np.float64)
    d = d / np.linalg.norm(d)

    def sample(u):
        n = dr.width(u.x)
        inc = tuple(dr.zeros(mi.Float, n) + float(c) for c in d)
        x, y, z = sample_direction(phase, inc, u.x, u.y)
        return mi.Vector3f(x, y, z)

    def pdf(w):
        cos = d[0] * w.x.numpy() + d[1] * w.y.numpy() + d[2] * w.z.numpy()
        return mi.Float(phase.pdf(np.clip(cos, -1, 1)).astype(np.float32))

    test = ChiSquareTest(
        domain=SphericalDomain(), sample_func=sample, pdf_func=pdf, sample_dim=2, ires=ires, seed=seed
    )
    ok = test.run(significance_level=0.01)
    assert ok, test.messages


@pytest.mark.parametrize("g", [0.9, 0.5, 0.2, 0.0, -0.5])
def test_henyey_greenstein_sampler_chi2(g):
    """HG sampler vs its pdf about the +z pole; chi-square test at 1 % significance, seed 0."""
    _run_chi2(HenyeyGreenstein(g), (0.0, 0.0, 1.0))


def test_isotropic_sampler_chi2():
    """Isotropic sampler vs 1/(4 pi); chi-square test at 1 % significance, seed 0."""
    _run_chi2(Isotropic(), (0.0, 0.0, 1.0))


@pytest.mark.parametrize("incoming", [(1.0, 0.0, 0.0), (0.3, -0.8, 0.5), (0.0, 0.0, -1.0)])
def test_rotation_about_other_directions_chi2(incoming):
    """HG g = 0.9 about the beam direction +x, an oblique and the -z direction (the frame's branch
    change): chi-square test at 1 % significance, seed 1."""
    _run_chi2(HenyeyGreenstein(0.9), incoming, seed=1)


def test_engine_phase_pdf_matches_scene():
    """The engine's pdf (used by the side view) equals the scene's numpy pdf to float32 rounding."""
    from mspsf.mc.sampling import phase_pdf

    cos = np.linspace(-1, 1, 1001)
    for phase in (HenyeyGreenstein(0.9), HenyeyGreenstein(-0.5), HenyeyGreenstein(0.0), Isotropic()):
        ours = phase_pdf(phase, dr.llvm.Float(cos.astype(np.float32))).numpy()
        np.testing.assert_allclose(ours, phase.pdf(cos), rtol=2e-5)
    # normalisation over the sphere
    hg = HenyeyGreenstein(0.7)
    mu = np.linspace(-1, 1, 200001)
    assert math.isclose(
        2 * math.pi * np.trapezoid(phase_pdf(hg, dr.llvm.Float(mu)).numpy(), mu), 1, rel_tol=1e-4
    )


def test_free_flight_is_exponential():
    """Free-flight lengths: mean 1/c and P(t > 1/c) = exp(-1) within 5 sigma (10^6 samples, seed 3)."""
    from mspsf.mc.sampling import free_flight

    rng = dr.llvm.PCG32(1_000_000, 3)
    c = 0.4611
    t = free_flight(rng.next_float32(), 1 / c).numpy().astype(np.float64)
    n = t.size
    assert abs(t.mean() * c - 1) < 5 / math.sqrt(n)
    p = np.mean(t > 1 / c)
    assert abs(p - math.exp(-1)) < 5 * math.sqrt(math.exp(-1) * (1 - math.exp(-1)) / n)
