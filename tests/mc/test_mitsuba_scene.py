"""The tank as a Mitsuba 3 scene, and the Mitsuba light tracer's API and bookkeeping (deterministic checks).

Lengths in mm, coefficients in 1/mm. No statistical test here except where a docstring says so.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, TankResult, simulate
from mspsf.mc.mitsuba_ref import (
    EMITTER_GAP,
    PENCIL_RADIUS,
    tank_scene,
    tank_scene_dict,
)
from mspsf.scene import Beam, DensityGrid, HenyeyGreenstein, Isotropic, Medium, Tank

mi = pytest.importorskip("mitsuba")


def _mitsuba(*args, **kwargs) -> TankResult:
    """The Mitsuba light tracer through the one entry point of both engines."""
    return simulate(*args, engine="mitsuba", **kwargs)


def _hetero_tank(beam: float = 0.0) -> Tank:
    rng = np.random.default_rng(7)
    return Tank(
        Medium(0.01, 0.2, HenyeyGreenstein(0.7)),
        length=20.0,
        width=12.0,
        height=10.0,
        beam=Beam(beam),
        density=DensityGrid(0.2 + rng.random((5, 4, 3))),
    )


def _medium(scene):
    return next(s for s in scene.shapes() if not s.is_emitter()).interior_medium()


def test_density_grid_layout_matches_values_ix_iy_iz():
    """Mitsuba's sigma_t at points inside every voxel equals c * values[ix, iy, iz] (nearest lookup,
    cell-centred voxels over the box): checks the [z, y, x] transposition and the grid's to_world."""
    tank = _hetero_tank()
    scene = tank_scene(tank)
    medium = _medium(scene)
    assert not medium.is_homogeneous()
    rho = tank.density.values
    nx, ny, nz = rho.shape
    ix, iy, iz = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"))
    rng = np.random.default_rng(1)
    fx, fy, fz = (0.05 + 0.9 * rng.random(ix.size) for _ in range(3))  # anywhere inside the voxel
    x = (ix + fx) * tank.length / nx
    y = (iy + fy) * tank.width / ny - tank.width / 2
    z = (iz + fz) * tank.height / nz - tank.height / 2
    import drjit as dr

    mei = dr.zeros(mi.MediumInteraction3f, ix.size)
    mei.p = mi.Point3f(x.astype(np.float32), y.astype(np.float32), z.astype(np.float32))
    sigma_s, _, sigma_t = medium.get_scattering_coefficients(mei, mi.Bool(True))
    c = tank.medium.extinction
    np.testing.assert_allclose(sigma_t.numpy().ravel(), c * rho[ix, iy, iz], rtol=1e-5)
    np.testing.assert_allclose(sigma_s.numpy().ravel(), tank.medium.scattering * rho[ix, iy, iz], rtol=1e-5)


def test_scene_geometry_emitter_and_unit_power():
    """The cube spans the tank's box; emitter rays start EMITTER_GAP mm before x = 0 on the beam disk,
    travel along +x, carry weight 1 (unit emitted power per photon) and first hit the entry face."""
    tank = Tank(Medium(0.01, 0.1, Isotropic()), length=30.0, width=20.0, height=14.0, beam=Beam(2.0))
    scene = tank_scene(tank)
    bbox = scene.bbox()
    np.testing.assert_allclose(np.array(bbox.min), [-EMITTER_GAP, -10.0, -7.0], atol=1e-5)
    np.testing.assert_allclose(np.array(bbox.max), [30.0, 10.0, 7.0], atol=1e-5)
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(3, 4096)
    ray, weight, _ = scene.sample_emitter_ray(
        mi.Float(0.0), sampler.next_1d(), sampler.next_2d(), sampler.next_2d(), mi.Bool(True)
    )
    np.testing.assert_allclose(weight.numpy(), 1.0, rtol=1e-5)
    o, d = ray.o.numpy(), ray.d.numpy()
    np.testing.assert_allclose(d[0], 1.0, atol=1e-6)
    r = np.hypot(o[1], o[2])
    assert r.max() <= 2.0 + 1e-5 and r.max() > 1.9
    # Uniform on the disk: P(r < 1 mm) = 1/4 (binomial, |z| < 4.5, confidence > 99.99 %).
    frac = np.mean(r < 1.0)
    assert abs(frac - 0.25) < 4.5 * math.sqrt(0.25 * 0.75 / r.size)
    si = scene.ray_intersect(ray)
    np.testing.assert_allclose(si.p.numpy()[0], 0.0, atol=1e-5)
    np.testing.assert_allclose(si.t.numpy(), EMITTER_GAP, atol=1e-3)  # Mitsuba offsets ray origins


def test_pencil_beam_uses_tiny_disk():
    """A pencil beam (radius 0) becomes a disk of PENCIL_RADIUS (1e-3 mm)."""
    tank = Tank(Medium(0.01, 0.1), length=10.0, width=10.0, height=10.0)
    scene = tank_scene(tank)
    emitter_shape = next(s for s in scene.shapes() if s.is_emitter())
    assert emitter_shape.surface_area()[0] == pytest.approx(math.pi * PENCIL_RADIUS**2, rel=1e-4)
    r = _mitsuba(tank, 1000, seed=0, tallies=["escape"], progress=False)
    assert sum(r.escaped.values()) + r.absorbed + r.roulette_balance == pytest.approx(1.0, abs=1e-5)


def test_homogeneous_scene_dict_has_mitsuba_plugins():
    tank = Tank(Medium(0.0003, 0.05, HenyeyGreenstein(0.9)), length=10.0, width=10.0, height=10.0)
    d = tank_scene_dict(tank)
    assert d["tank"]["type"] == "cube" and d["tank"]["bsdf"]["type"] == "null"
    assert d["tank"]["interior"]["type"] == "homogeneous"
    assert d["tank"]["interior"]["phase"] == {"type": "hg", "g": 0.9}
    assert d["beam"]["emitter"]["type"] == "directionalarea"
    assert _hetero_tank().density is not None
    assert tank_scene_dict(_hetero_tank())["tank"]["interior"]["sigma_t"]["type"] == "gridvolume"


def test_engine_dispatch_and_validation():
    tank = Tank(Medium(0.05, 0.2, HenyeyGreenstein(0.5)), length=10.0, width=10.0, height=10.0)
    r = simulate(tank, 2000, seed=1, tallies=["escape"], progress=False, engine="mitsuba")
    assert isinstance(r, TankResult) and r.backend.startswith("mitsuba:")
    with pytest.raises(ValueError, match="engine"):
        simulate(tank, 10, seed=1, engine="pbrt")
    with pytest.raises(ValueError, match="photons"):
        simulate(tank, 0, seed=1, engine="mitsuba")
    with pytest.raises(ValueError, match="max_angle"):
        _mitsuba(tank, 10, seed=1, max_angle=200)


def test_same_seed_same_numbers_and_bookkeeping_closes():
    """Same seed: identical tallies (fixed-point sums); other seed: different. Without roulette the
    escaped + absorbed weight is 1 to float32 rounding (1e-5); with roulette the balance closes it."""
    tank = _hetero_tank(beam=0.5)
    kw = dict(tallies=["slice", "fluence", "axis", "escape", "side_view"], progress=False, batch_size=3000)
    r1 = _mitsuba(tank, 5000, seed=4, **kw)
    r2 = _mitsuba(tank, 5000, seed=4, **kw)
    r3 = _mitsuba(tank, 5000, seed=5, **kw)
    for name in ("slice", "axis", "side_view"):
        assert np.array_equal(getattr(r1, name), getattr(r2, name))
    assert np.array_equal(r1.fluence.scattered, r2.fluence.scattered) and r1.escaped == r2.escaped
    assert not np.array_equal(r1.slice, r3.slice)
    total = sum(r1.escaped.values()) + r1.absorbed + r1.roulette_balance + r1.truncated_weight
    assert total == pytest.approx(1.0, abs=1e-5)
    r0 = _mitsuba(tank, 5000, seed=4, tallies=["escape"], roulette=0.0, progress=False)
    assert r0.roulette_balance == 0.0
    assert sum(r0.escaped.values()) + r0.absorbed == pytest.approx(1.0, abs=1e-5)
    ds = r1.to_dataset()
    assert ds.attrs["backend"] == "mitsuba:llvm_ad_mono" and "side_view" in ds
    back = TankResult.from_dataset(ds)
    assert np.array_equal(back.slice, r1.slice)


def test_uncollided_axis_follows_beer_lambert():
    """Uncollided axial fluence of the pencil beam = exp(-c x) / (pi r^2), collision estimator with
    binomial errors per 2 mm bin: |z| < 4.5 in all 20 bins (confidence > 99.9 %), 1e5 photons, seed 11
    (an analytic check of the Mitsuba tracer alone)."""
    a, b = 0.01, 0.04
    c = a + b
    tank = Tank(Medium(a, b, HenyeyGreenstein(0.9)), length=40.0, width=20.0, height=20.0)
    grid = TallyGrid(dx=2.0, axis_radius=0.5)
    n = 100_000
    r = _mitsuba(tank, n, seed=11, tallies=["axis"], grid=grid, progress=False)
    edges = np.arange(21) * 2.0
    expected = (np.exp(-c * edges[:-1]) - np.exp(-c * edges[1:])) / (c * 2.0) / (math.pi * 0.5**2)
    p = np.exp(-c * edges[:-1]) - np.exp(-c * edges[1:])
    sigma = np.sqrt(n * p * (1 - p)) / (c * n * math.pi * 0.5**2 * 2.0)
    z = (r.axis_uncollided - expected) / sigma
    assert np.all(np.abs(z) < 4.5), z


def test_max_events_guard_truncates_and_warns():
    """max_events = 2 in a dense tank: photons are stopped, a TruncationWarning is raised, and the
    truncated weight closes the bookkeeping (escaped + absorbed + roulette + truncated = 1 to 1e-5)."""
    from mspsf.mc import TruncationWarning

    tank = Tank(Medium(0.01, 1.0, HenyeyGreenstein(0.5)), length=20.0, width=20.0, height=20.0)
    with pytest.warns(TruncationWarning):
        r = _mitsuba(tank, 2000, seed=3, tallies=["escape"], max_events=2, progress=False)
    assert r.truncated_photons > 1000 and r.events <= 2 * 2000
    total = sum(r.escaped.values()) + r.absorbed + r.roulette_balance + r.truncated_weight
    assert total == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize(
    "medium, density",
    [
        (Medium(0.1, 0.0), None),  # pure absorber: no scattering events, Beer-Lambert transmission
        (Medium(0.0, 0.0), None),  # vacuum
        (Medium(0.1, 0.2), np.zeros((2, 2, 2))),  # empty density grid
    ],
)
def test_degenerate_media(medium, density):
    """Pure absorber, vacuum and an all-zero density grid: no scattering events; the transmitted
    fraction through x+ is exp(-c L) within 4.5 binomial standard errors (> 99.99 %), 2e4 photons."""
    tank = Tank(medium, length=10.0, width=10.0, height=10.0, density=density)
    r = _mitsuba(tank, 20_000, seed=2, progress=False)
    assert r.events == 0
    c = medium.extinction if density is None else 0.0
    p = math.exp(-c * 10.0)
    assert abs(r.escaped["x+"] - p) <= 4.5 * math.sqrt(p * (1 - p) / 20_000) + 1e-6
    assert r.escaped["x+"] + r.absorbed == pytest.approx(1.0, abs=1e-5)
