"""The diffuse field (``mspsf.render.diffuse``) against its two analytic limits, a point source in
an unbounded medium (grid 33^3, 1 mm voxels, the source in the centre voxel):

- thick (``kappa = 2 /mm``, ``a = 0.005 /mm``): diffusion theory's ``phi ∝ exp(-mu r) / r`` with
  ``mu = sqrt(3 a kappa) = 0.173 /mm``; measured slopes of ``log(r phi)`` 0.18-0.20 /mm (the flux
  limiter adds ``|grad phi| / phi`` to ``3 kappa``), so the bound is 20 %. With the full extinction
  ``c = 9.98 /mm`` in place of ``kappa`` (the wrong coefficient) the slope is 0.39-0.40 /mm: outside.
- vacuum (``kappa = a = 0``): free streaming, ``phi = P / (4 pi r^2)`` and ``|F| = phi``; measured
  ``4 pi r^2 phi / P`` = 0.92-1.17 on a 41^3 grid, bound 25 %.
"""

import numpy as np
import pytest

from mspsf.render.diffuse import diffuse_field
from mspsf.render.renderer import RenderSettings

N = 33
C = N // 2


def _point(kappa: float, absorption: float):
    q = np.zeros((N, N, N))
    q[C, C, C] = 1.0  # power 1 in a 1 mm^3 voxel
    field = diffuse_field(q, np.full(q.shape, kappa), np.full(q.shape, absorption), 1.0)
    return np.arange(N - C, dtype=float), field.fluence[C, C, C:], field


@pytest.mark.parametrize("kappa, inside", [(2.0, True), (9.98, False)])
def test_thick_medium_decays_with_the_diffusion_length(kappa, inside):
    r, phi, _ = _point(kappa, 0.005)
    slope = -np.diff(np.log(r[3:12:4] * phi[3:12:4])) / 4.0
    expected = np.sqrt(3.0 * 0.005 * 2.0)  # kappa = 2 /mm is the medium's transport extinction
    assert np.all(np.abs(slope / expected - 1.0) < 0.2) == inside, f"slopes {slope}, expected {expected:.3f}"


def test_vacuum_streams_freely():
    r, phi, field = _point(0.0, 0.0)
    ratio = (4.0 * np.pi * r**2 * phi)[2:11]
    assert np.all(np.abs(ratio - 1.0) < 0.25), ratio
    np.testing.assert_allclose(np.abs(field.flux[2, C, C, C + 2 : N - 1]), phi[2:-1], rtol=0.01)


def test_no_source_no_light():
    field = diffuse_field(np.zeros((4, 4, 4)), np.ones((4, 4, 4)), np.ones((4, 4, 4)), 1.0)
    assert not field.fluence.any() and field.iterations == 0


@pytest.mark.parametrize("kwargs, name", [({"h": 0.0}, "h"), ({"kappa": np.ones((3, 3, 3))}, "shapes")])
def test_bad_input_is_refused(kwargs, name):
    args = {
        "source": np.ones((4, 4, 4)),
        "kappa": np.ones((4, 4, 4)),
        "absorption": np.ones((4, 4, 4)),
        "h": 1.0,
    }
    with pytest.raises(ValueError, match=name):
        diffuse_field(**(args | kwargs))


@pytest.mark.parametrize("value", [1, 2000, 3.5])
def test_bad_diffuse_resolution_is_refused(value):
    with pytest.raises(ValueError, match="diffuse_resolution"):
        RenderSettings(diffuse_resolution=value)
