"""The diffuse field's first flight (:func:`mspsf.render.diffuse.first_flight`) against closed forms.

- A point source (one voxel) in a homogeneous medium: the fluence at distance ``r`` is
  ``P e^{-c r} / (4 pi r^2)`` and the flux ``phi r / |r|`` (uncollided light streams radially).
- A uniform source in a transport-thin sphere of radius ``R`` without extinction: the fluence at the
  centre is ``q R``. Flux-limited diffusion alone has the light streaming outward and gives 0.32 of
  that at the centre (measured, 16^3 voxels of 10 mm, R = 70 mm); the first-collision field (uncollided
  plus the diffusion of what it scatters) gives 0.99.
- Heterogeneous extinction: a voxel whose extinction is one of the nodes gets exactly that node's
  convolution, and one between two nodes their blend, linear in ``1 / c``.
- Occluded voxels hold no source and no light; bad input is refused with the name of what is wrong.
"""

import numpy as np
import pytest

from mspsf.render.diffuse import diffuse_field, extinction_nodes, first_collision_field, first_flight


def test_point_source_matches_the_closed_form():
    n, h, c = 33, 10.0, 0.01
    q = np.zeros((n, n, n))
    q[16, 16, 16] = 1.0 / h**3  # power 1 in the voxel
    phi, flux = first_flight(q, np.full(q.shape, c), h)
    for k in (3, 6, 12):  # voxels along +x at r = k h
        r = k * h
        assert phi[16 + k, 16, 16] == pytest.approx(np.exp(-c * r) / (4 * np.pi * r * r), rel=1e-9)
        assert flux[0, 16 + k, 16, 16] == pytest.approx(phi[16 + k, 16, 16], rel=1e-9)
        assert abs(flux[1, 16 + k, 16, 16]) < 1e-12 * phi[16 + k, 16, 16]
    assert phi[16, 16, 16] > phi[17, 16, 16]  # the source's own voxel, integrated


def test_thin_sphere_fluence_and_what_diffusion_alone_misses():
    n, h, radius = 16, 10.0, 70.0
    centre = (np.arange(n) + 0.5) * h - n * h / 2
    x, y, z = np.meshgrid(centre, centre, centre, indexing="ij")
    inside = np.sqrt(x * x + y * y + z * z) < radius
    q = np.where(inside, 1.0, 0.0)
    tiny = np.where(inside, 1e-6, 0.0)  # scattering and transport extinction: optically thin
    field = first_collision_field(q, tiny, tiny, tiny, 0.1 * tiny, h, None)
    core = (n // 2 - 1, n // 2)
    at_centre = field.fluence[core[0] : core[1] + 1, core[0] : core[1] + 1, core[0] : core[1] + 1].mean()
    assert at_centre == pytest.approx(radius, rel=0.10)
    diffusion_only = diffuse_field(q, tiny, 0.1 * tiny, h)
    low = diffusion_only.fluence[core[0] : core[1] + 1, core[0] : core[1] + 1, core[0] : core[1] + 1].mean()
    assert low < 0.6 * radius  # what flux-limited diffusion alone gives there


def test_heterogeneous_extinction_is_interpolated_between_nodes():
    n, h = 12, 20.0
    rng = np.random.default_rng(4)
    q = rng.random((n, n, n))
    c = np.full((n, n, n), 0.02)
    c[:6] = 0.005
    nodes = extinction_nodes(c, h)
    assert nodes[0] == 0 and nodes[-1] == pytest.approx(0.02)
    assert np.all(np.diff(nodes[1:]) > 0) and np.allclose(nodes[2:] / nodes[1:-1], 2.0)
    assert 0.005 in nodes
    mixed, _ = first_flight(q, c, h)
    for value, half in ((0.005, slice(0, 6)), (0.02, slice(6, None))):
        alone, _ = first_flight(q, np.full(c.shape, value), h)
        np.testing.assert_allclose(mixed[half], alone[half], rtol=1e-9)


def test_between_nodes_the_blend_is_linear_in_one_over_c():
    """A voxel between two nodes gets the blend of their convolutions with weights linear in ``1 / c``
    (exact for the fluence ``Q / c`` deep in a homogeneous medium)."""
    n, h = 10, 20.0
    q = np.random.default_rng(5).random((n, n, n))
    c = np.full((n, n, n), 0.04)
    c[3, 4, 5] = 0.03  # between the nodes 0.02 and 0.04
    nodes = extinction_nodes(c, h)
    assert 0.02 in nodes and 0.04 in nodes
    mixed, _ = first_flight(q, c, h)
    lo, _ = first_flight(q, np.full(c.shape, 0.02), h)
    hi, _ = first_flight(q, np.full(c.shape, 0.04), h)
    t = (1 / 0.02 - 1 / 0.03) / (1 / 0.02 - 1 / 0.04)
    assert mixed[3, 4, 5] == pytest.approx((1 - t) * lo[3, 4, 5] + t * hi[3, 4, 5], rel=1e-9)


def test_occluded_voxels_hold_no_source_and_no_light():
    n, h = 8, 10.0
    q = np.ones((n, n, n))
    c = np.full((n, n, n), 0.01)
    free = np.ones((n, n, n), bool)
    free[:2] = False
    field = first_collision_field(q, c, 0.5 * c, 0.6 * c, 0.5 * c, h, free)
    assert np.all(field.fluence[:2] == 0) and np.all(field.flux[:, :2] == 0)
    alone, _ = first_flight(np.where(free, q, 0.0), c, h)
    assert np.all(field.fluence[2:] >= alone[2:]) and field.fluence[2:].sum() > alone[2:].sum()


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="extinction shape"):
        first_flight(np.zeros((2, 2, 2)), np.zeros((2, 2, 3)), 1.0)
    with pytest.raises(ValueError, match="source shape"):
        first_flight(np.zeros((2, 2)), np.zeros((2, 2)), 1.0)
    with pytest.raises(ValueError, match="negative or not finite"):
        first_flight(np.zeros((2, 2, 2)), np.full((2, 2, 2), -1.0), 1.0)
    with pytest.raises(ValueError, match="negative or not finite"):
        first_flight(np.full((2, 2, 2), np.nan), np.zeros((2, 2, 2)), 1.0)
    for h in (0.0, float("nan")):
        with pytest.raises(ValueError, match="h = "):
            first_flight(np.zeros((2, 2, 2)), np.zeros((2, 2, 2)), h)
    with pytest.raises(ValueError, match="medium shape"):
        first_collision_field(np.ones((2, 2, 2)), np.ones((2, 2, 2)), np.ones((2, 2, 2)), np.ones((2, 2, 2)),
                              np.ones((2, 2, 2)), 1.0, np.ones((2, 2), bool))  # fmt: skip
