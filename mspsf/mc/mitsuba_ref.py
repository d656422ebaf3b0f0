"""The second, independent photon Monte Carlo reference: a light tracer on Mitsuba 3's objects.

The tank becomes a Mitsuba scene (:func:`tank_scene_dict`): a ``cube`` with a ``null`` BSDF holding
a ``homogeneous`` medium, or a ``heterogeneous`` one whose extinction is a ``gridvolume`` of the
tank's density grid (nearest-voxel lookup, as in :class:`mspsf.scene.DensityGrid`), with the ``hg``
(or ``isotropic``) phase function; the beam is a ``directionalarea`` emitter on a ``disk`` just in
front of the entry face, facing +x, with radiance ``1 / area`` so that it emits unit power.

:func:`run_mitsuba` walks photons with Mitsuba's own sampling routines only (none of
:mod:`mspsf.mc.sampling` or the custom walk is used; the two engines share only the tally bins of
:mod:`mspsf.mc.tallies` and the :class:`~mspsf.mc.TankResult` container):

* a photon is ``scene.sample_emitter_ray`` (position uniform on the disk, direction +x, weight =
  emitted power / photon = 1; checked at run time), its random numbers from Mitsuba's
  ``independent`` sampler;
* geometry is ``scene.ray_intersect``: the first hit is the cube's entry face (the medium starts
  there); a photon whose flight reaches the cube's surface from inside has escaped through the face
  given by the surface normal;
* free flights are ``medium.sample_interaction`` (exponential with the medium's majorant: delta
  tracking); a tentative collision is real with probability ``sigma_t / majorant`` (always, in a
  homogeneous medium), where the weight is multiplied by ``sigma_s / sigma_t`` and the direction
  drawn with the medium's phase function ``sample`` (its sample weight multiplied in): a scattering
  event (with ``sigma_s = 0``, a pure absorber, the real collision absorbs the photon instead);
* Russian roulette below ``roulette`` and the ``max_events`` guard as documented in
  :func:`mspsf.mc.simulate`, so the bookkeeping of the result is the same.

Tallies (definitions of :class:`mspsf.mc.TankResult`):

* ``fluence`` / ``axis``: the collision estimator ``weight / majorant`` at every TENTATIVE
  collision (real or null) in the bin, split by whether the photon has scattered yet. The tentative
  collisions are a Poisson process of rate ``majorant`` along the path, so its expectation is the
  track length in the bin (fluence x volume) whatever the majorant: the same quantity, with the
  same estimator, as the custom engine (which scores ``weight / c_major`` at its tentative
  collisions).
* ``slice``: the scattered weight ``weight * sigma_s / sigma_t`` at every real collision in the
  laser plane whose photon arrived within ``max_angle`` of +x.
* ``side_view``: at every real collision, the scattered weight times the phase function's ``eval``
  towards +y times the transmittance to the ``y = width / 2`` wall (distance from
  ``scene.ray_intersect`` along +y): ``exp(-sigma_t t)`` in a homogeneous medium, an unbiased
  ratio-tracking estimate (product of ``1 - sigma_t / majorant`` over tentative collisions drawn
  with ``sample_interaction``) in a heterogeneous one.
* ``escape``: weight leaving through each face, absorbed weight, roulette balance.

Pencil beam (``beam.radius == 0``): the emitter is a disk of radius :data:`PENCIL_RADIUS`
(1e-3 mm, a thousandth of the default bin), far below any tally bin. Lanes: one photon per lane and
one kernel per batch (no lane refilling); tallies are summed in 64-bit fixed point, so the same
seed gives the same numbers on the same variant. Lengths in mm, coefficients in 1/mm.

>>> from mspsf.scene import Medium, Tank
>>> r = simulate(Tank(Medium(0.01, 0.1), 20.0, 20.0, 20.0), 1000, seed=1, engine='mitsuba')  # doctest: +SKIP
"""

from __future__ import annotations

import hashlib
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from mspsf.mc.run_args import RunArguments, TruncationWarning
from mspsf.mc.tallies import (
    ACC_ABSORBED,
    ACC_DONE,
    ACC_EVENTS,
    ACC_FACE,
    ACC_GAINED,
    ACC_KILLED,
    ACC_SIZE,
    ACC_TRUNC_N,
    ACC_TRUNC_W,
    FACES,
    RADIAL_TALLIES,
    ResolvedGrid,
)
from mspsf.scene import HenyeyGreenstein, Isotropic, Tank

__all__ = [
    "DEFAULT_MITSUBA_BATCH",
    "EMITTER_GAP",
    "PENCIL_RADIUS",
    "mitsuba_variant",
    "run_mitsuba",
    "tank_scene",
    "tank_scene_dict",
]

PENCIL_RADIUS = 1e-3
"""Radius (mm) of the emitter disk standing in for a pencil beam (``beam.radius == 0``)."""

EMITTER_GAP = 1e-2
"""Distance (mm) of the emitter disk in front of the entry face x = 0 (outside the tank, in vacuum)."""

DEFAULT_MITSUBA_BATCH = 1 << 20
"""Photons per kernel launch (one photon per lane)."""

FIXED = float(2**32)
VIEW_FIXED = float(2**28)

# Ends of a walk, stored per lane: 0..5 escaped through FACES[i], then these.
_END_KILLED = 6
_END_TRUNCATED = 7
_END_ABSORBED = 8  # albedo 0: a real collision absorbs the photon
_END_ALIVE = 9


def mitsuba_variant(backend: str) -> str:
    """The Mitsuba variant for a Dr.Jit backend: ``llvm_ad_mono`` or ``cuda_ad_mono``."""
    return {"llvm": "llvm_ad_mono", "cuda": "cuda_ad_mono"}[backend]


def _set_variant(backend: str):
    import mitsuba as mi

    variant = mitsuba_variant(backend)
    if mi.variant() != variant:
        mi.set_variant(variant)
    return mi


# ---------------------------------------------------------------------------------------- scene
def _phase_dict(tank: Tank) -> dict[str, Any]:
    phase = tank.medium.phase
    if isinstance(phase, HenyeyGreenstein):
        return {"type": "hg", "g": float(phase.g)}
    if isinstance(phase, Isotropic):
        return {"type": "isotropic"}
    raise ValueError(f"phase = {phase!r} is not supported; valid: HenyeyGreenstein(g) or Isotropic()")


def tank_shape_dict(tank: Tank, volume: dict[str, Any] | None = None) -> dict[str, Any]:
    """The tank as a Mitsuba ``cube`` with a ``null`` BSDF around its medium (a variant must be set)."""
    import mitsuba as mi

    T = mi.ScalarTransform4f
    return {
        "type": "cube",
        "to_world": T()
        .translate([tank.length / 2, 0.0, 0.0])
        .scale([tank.length / 2, tank.width / 2, tank.height / 2]),
        "bsdf": {"type": "null"},
        "interior": _medium_dict(tank, volume),
    }


def _medium_dict(tank: Tank, volume: dict[str, Any] | None = None) -> dict[str, Any]:
    import mitsuba as mi

    m = tank.medium
    c = m.extinction
    albedo = m.albedo
    if tank.density is None:
        return {
            "type": "homogeneous",
            "sigma_t": {"type": "uniform", "value": c},
            "albedo": {"type": "uniform", "value": albedo},
            "phase": _phase_dict(tank),
        }
    grid_to_world = (
        mi.ScalarTransform4f()
        .translate([0.0, -tank.width / 2, -tank.height / 2])
        .scale([tank.length, tank.width, tank.height])
    )
    if volume is None:
        # Mitsuba's grids are indexed [z, y, x, channel]; ours are values[ix, iy, iz].
        data = np.ascontiguousarray(np.transpose(tank.density.values, (2, 1, 0))[..., None], dtype=np.float32)
        volume = {"grid": mi.VolumeGrid(data)}
    return {
        "type": "heterogeneous",
        "sigma_t": {"type": "gridvolume", "filter_type": "nearest", "to_world": grid_to_world, **volume},
        "scale": c,
        "albedo": {"type": "constvolume", "value": albedo},
        "phase": _phase_dict(tank),
    }


def _beam_radius(tank: Tank) -> float:
    return tank.beam.radius if tank.beam.radius > 0 else PENCIL_RADIUS


def tank_scene_dict(tank: Tank) -> dict[str, Any]:
    """The tank as a Mitsuba 3 scene dictionary (for ``mitsuba.load_dict``); lengths in mm.

    The box x in [0, length], |y| <= width/2, |z| <= height/2 is a ``cube`` with a ``null`` BSDF and
    the medium inside (``homogeneous``, or ``heterogeneous`` with a nearest-voxel ``gridvolume`` of
    the density grid times the extinction ``c``, albedo ``b / c``); the beam a ``directionalarea``
    emitter of unit power on a disk of the beam's radius (:data:`PENCIL_RADIUS` for a pencil beam)
    :data:`EMITTER_GAP` mm in front of x = 0, facing +x. No camera: the light tracer needs none (the
    scene that ``mitsuba`` renders is :func:`mspsf.mc.mitsuba_export.write_scene_xml`'s). Without a
    Mitsuba variant set, ``llvm_ad_mono`` is set.
    """
    import mitsuba as mi

    if mi.variant() is None:
        _set_variant("llvm")
    if not isinstance(tank, Tank):
        raise ValueError(f"tank = {tank!r} is not a mspsf.scene.Tank")
    T = mi.ScalarTransform4f
    r = _beam_radius(tank)
    return {
        "type": "scene",
        "tank": tank_shape_dict(tank),
        "beam": {
            "type": "disk",
            # Exact matrix (local z, the disk's normal, to +x): a rotate() leaves float residues.
            "to_world": T(
                [[0.0, 0.0, r, -EMITTER_GAP], [0.0, r, 0.0, 0.0], [-r, 0.0, 0.0, 0.0], [0, 0, 0, 1]]
            ),
            "bsdf": {"type": "diffuse", "reflectance": {"type": "uniform", "value": 0.0}},
            "emitter": {
                "type": "directionalarea",
                "radiance": {"type": "uniform", "value": 1.0 / (math.pi * r * r)},
            },
        },
    }


def tank_scene(tank: Tank, backend: str = "llvm"):
    """``mitsuba.load_dict(tank_scene_dict(tank))`` in the variant of ``backend``."""
    mi = _set_variant(backend)
    return mi.load_dict(tank_scene_dict(tank))


# ---------------------------------------------------------------------------------------- engine
@dataclass(frozen=True)
class MitsubaConfig:
    """Validated parameters of one run of the Mitsuba light tracer (the fields TankResult reads)."""

    tallies: frozenset[str]
    grid: ResolvedGrid
    cos_max: float | None
    max_events: int
    roulette: float
    batch_size: int
    backend: str


def _batch_seed(seed: int, batch: int) -> int:
    """A 32-bit sampler seed for batch ``batch`` of a run with ``seed`` (BLAKE2b of both)."""
    h = hashlib.blake2b(f"mspsf-mitsuba:{int(seed)}:{int(batch)}".encode(), digest_size=4)
    return int.from_bytes(h.digest(), "little")


def run_mitsuba(args: RunArguments, backend: str | None, progress: bool):
    """Shine the photons of a validated run into its tank with the Mitsuba light tracer; return a
    TankResult (:func:`mspsf.mc.simulate` checks the arguments and dispatches here).

    Same tallies and normalisation (per launched photon) as the custom engine (lengths in mm);
    ``args.batch_size`` photons are walked per kernel, one per lane. ``backend`` ``"llvm"`` runs the
    ``llvm_ad_mono`` variant, ``"cuda"`` ``cuda_ad_mono``. The same seed gives the same tallies on the
    same variant; the random numbers differ from the custom engine's (the engines share no sampling
    code).
    """
    from mspsf.backend import require_backend

    custom_only = args.tallies & {*RADIAL_TALLIES, "slice_filters"}
    if custom_only:
        raise ValueError(
            f"tallies = {sorted(custom_only)!r} are not implemented by the Mitsuba "
            "engine; it records the slab tallies 'slice' and 'fluence' (engine='custom' has the others)"
        )
    tank = args.tank
    name = require_backend(backend)
    photons, seed, max_angle, max_events, batch_size = (
        args.photons,
        args.seed,
        args.max_angle,
        args.max_events,
        args.batch_size,
    )
    config = MitsubaConfig(
        tallies=args.tallies,
        grid=args.grid,
        cos_max=args.cos_max,
        max_events=max_events,
        roulette=args.roulette,
        batch_size=batch_size,
        backend=f"mitsuba:{mitsuba_variant(name)}",
    )
    from mspsf.mc.result import TankResult

    tracer = _LightTracer(tank, config, name)
    totals: dict[str, np.ndarray] = {}
    batches = -(-photons // batch_size)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=photons, unit="photon", unit_scale=True, desc="mspsf mitsuba")
    start = time.perf_counter()
    try:
        for batch in range(batches):
            count = min(batch_size, photons - batch * batch_size)
            out = tracer.run(count, _batch_seed(seed, batch))
            for key, value in out.items():
                totals[key] = totals[key] + value if key in totals else value
            if bar is not None:
                bar.update(count)
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - start
    result = TankResult.from_sums(tank, photons, seed, max_angle, config, totals, seconds, tracer.c_ref)
    if result.truncated_photons > 0:
        warnings.warn(
            f"{result.truncated_photons} of {photons} photons reached max_events = {max_events} "
            f"(weight {result.truncated_weight:.3g} per launched photon); raise max_events "
            "(simulate(max_events=...), mspsf mc --max-events)",
            TruncationWarning,
            stacklevel=2,
        )
    return result


class _LightTracer:
    """The scene and constants of a run; :meth:`run` traces one batch in one symbolic loop."""

    def __init__(self, tank: Tank, config: MitsubaConfig, backend: str) -> None:
        mi = _set_variant(backend)
        self.mi, self.tank, self.config = mi, tank, config
        self.scene = mi.load_dict(tank_scene_dict(tank))
        tank_shape = [s for s in self.scene.shapes() if not s.is_emitter()]
        self.medium = tank_shape[0].interior_medium()
        self.hetero = not self.medium.is_homogeneous()
        # Reference extinction for the fixed-point fluence sums (w / majorant is scaled by it).
        c = tank.medium.extinction
        self.c_ref = c * (tank.density.maximum if tank.density is not None else 1.0)
        if self.c_ref <= 0:
            self.c_ref = 1.0

    def _mode(self, size: int):
        import drjit as dr

        if not self.config.backend.startswith("mitsuba:llvm"):
            return dr.ReduceMode.Auto
        if size * 8 * max(1, dr.thread_count()) <= (1 << 30):
            return dr.ReduceMode.Expand
        return dr.ReduceMode.Local

    def run(self, count: int, sampler_seed: int) -> dict[str, np.ndarray]:
        import drjit as dr

        mi = self.mi
        cfg, grid, tank = self.config, self.config.grid, self.tank
        names = cfg.tallies
        scene, medium = self.scene, self.medium
        Float, UInt32, UInt64, Bool = mi.Float, mi.UInt32, mi.UInt64, mi.Bool
        hetero = self.hetero
        c_ref = self.c_ref
        roulette = cfg.roulette
        half_w = tank.width / 2

        nplane = grid.nz * grid.nx
        targets: dict[str, Any] = {}
        if "slice" in names:
            targets["slice"] = dr.zeros(UInt64, nplane)
        if "fluence" in names:
            targets["fluence"] = dr.zeros(UInt64, 2 * nplane)
        if "axis" in names:
            targets["axis"] = dr.zeros(UInt64, 2 * grid.nx)
        if "side_view" in names:
            targets["side_view"] = dr.zeros(UInt64, grid.nvz * grid.nvx)
        modes = {k: self._mode(dr.width(v)) for k, v in targets.items()}

        def fixed(value, scale=FIXED):
            return UInt64(dr.fma(value, scale, 0.5))

        sampler = mi.load_dict({"type": "independent"})
        sampler.seed(dr.opaque(UInt32, sampler_seed), count)  # opaque: one kernel for all batches
        phase_ctx = mi.PhaseFunctionContext(sampler, mi.TransportMode.Importance)

        # Photons: emitter rays; the first hit is the cube's entry face, where the medium starts.
        ray, weight, _ = scene.sample_emitter_ray(
            Float(0.0), sampler.next_1d(), sampler.next_2d(), sampler.next_2d(), Bool(True)
        )
        w0 = weight[0]
        si0 = scene.ray_intersect(ray)
        entered = si0.is_valid() & (si0.t < 2 * EMITTER_GAP + 1e-3)
        ray = si0.spawn_ray(ray.d)

        up = mi.Vector3f(0.0, 1.0, 0.0)

        def transmittance_up(p, active, smp):
            """Transmittance from p to the y = width/2 wall: exact (homogeneous) or ratio tracking."""
            ray_up = mi.Ray3f(p, up)
            dist = scene.ray_intersect(ray_up, active).t
            dist = dr.select(dr.isfinite(dist), dist, dr.maximum(half_w - p.y, 0.0))
            if not hetero:
                mei_h = dr.zeros(mi.MediumInteraction3f, dr.width(p))
                mei_h.p = p
                mei_h.t = Float(0.0)
                mei_h.wi = -up
                sigma_t = medium.get_scattering_coefficients(mei_h, active)[2][0]
                return dr.exp(-sigma_t * dist)

            def cond(r, remaining, tr, go, smp):
                return go

            def step(r, remaining, tr, go, smp):
                mei_r = medium.sample_interaction(r, smp.next_1d(go), UInt32(0), go)
                hit = go & mei_r.is_valid() & (mei_r.t < remaining)
                ratio = 1.0 - mei_r.sigma_t[0] / dr.maximum(mei_r.combined_extinction[0], 1e-30)
                tr = dr.select(hit, tr * ratio, tr)
                remaining = dr.select(hit, remaining - mei_r.t, remaining)
                r = mi.Ray3f(dr.select(hit, mei_r.p, r.o), r.d)
                go = hit & (tr > 0)
                return r, remaining, tr, go, smp

            state = (ray_up, Float(dist), dr.full(Float, 1.0, dr.width(p)), Bool(active), smp)
            _, _, tr, _, _ = dr.while_loop(state, cond, step, label="mspsf ratio tracking")
            return tr

        def body(ray, w, n, alive, end, absorbed, gained, smp):
            si = scene.ray_intersect(ray, alive)
            mei = medium.sample_interaction(ray, smp.next_1d(alive), UInt32(0), alive)
            collide = alive & mei.is_valid() & (mei.t < si.t)
            escape = alive & ~collide
            majorant = mei.combined_extinction[0]
            sigma_t = mei.sigma_t[0]
            sigma_s = mei.sigma_s[0]
            real = collide & (smp.next_1d(collide) * majorant < sigma_t)
            p = mei.p

            # Fluence tallies at every tentative collision: w / majorant (scaled by c_ref).
            score = w * (c_ref / dr.maximum(majorant, 1e-30))
            bxf = dr.floor(p.x * (1.0 / grid.dx))
            bx = UInt32(dr.maximum(bxf, 0.0))
            x_ok = (bxf >= 0) & (bxf < grid.nx)
            if "fluence" in names or "slice" in names:
                bzf = dr.floor((p.z - grid.z0) * (1.0 / grid.dz))
                in_plane = collide & x_ok & (dr.abs(p.y) < grid.dy / 2) & (bzf >= 0) & (bzf < grid.nz)
                cell = UInt32(dr.maximum(bzf, 0.0)) * grid.nx + bx
                if "fluence" in names:
                    offset = dr.select(n > 0, UInt32(nplane), UInt32(0))
                    dr.scatter_add(
                        targets["fluence"], fixed(score), cell + offset, in_plane, mode=modes["fluence"]
                    )
            if "axis" in names:
                on_axis = collide & x_ok & (dr.fma(p.y, p.y, p.z * p.z) < grid.axis_radius**2)
                offset = dr.select(n > 0, UInt32(grid.nx), UInt32(0))
                dr.scatter_add(targets["axis"], fixed(score), bx + offset, on_axis, mode=modes["axis"])

            albedo = dr.select(sigma_t > 0, sigma_s / dr.maximum(sigma_t, 1e-30), 0.0)
            w_s = w * albedo
            absorbed = dr.select(real, absorbed + (w - w_s), absorbed)
            if "slice" in names:
                keep = in_plane & real
                if cfg.cos_max is not None:
                    keep &= ray.d.x >= cfg.cos_max
                dr.scatter_add(targets["slice"], fixed(w_s), cell, keep, mode=modes["slice"])

            mei.wi = -ray.d
            phase = medium.phase_function()
            if "side_view" in names:
                vxf = dr.floor(p.x * (1.0 / grid.view_dx))
                vzf = dr.floor((p.z - grid.view_z0) * (1.0 / grid.view_dz))
                seen = real & (vxf >= 0) & (vxf < grid.nvx) & (vzf >= 0) & (vzf < grid.nvz)
                value = phase.eval_pdf(phase_ctx, mei, up, seen)[0][0]
                radiance = w_s * value * transmittance_up(p, seen, smp)
                pixel = UInt32(dr.maximum(vzf, 0.0)) * grid.nvx + UInt32(dr.maximum(vxf, 0.0))
                dr.scatter_add(
                    targets["side_view"], fixed(radiance, VIEW_FIXED), pixel, seen, mode=modes["side_view"]
                )

            # A real collision with sigma_s = 0 (no scattering at all) absorbs the photon: no event.
            scatter = real & (sigma_s > 0)
            wo, phase_weight, _ = phase.sample(
                phase_ctx, mei, smp.next_1d(scatter), smp.next_2d(scatter), scatter
            )
            new_d = dr.select(scatter, wo, ray.d)
            ray = mi.Ray3f(dr.select(collide, p, ray.o), new_d)
            w = dr.select(scatter, w_s * phase_weight[0], dr.select(real, 0.0, w))
            n = dr.select(scatter, n + 1, n)

            killed = dr.zeros(Bool, dr.width(w))
            if roulette > 0:
                play = scatter & (w < roulette) & (w > 0)
                survive = smp.next_1d(play) * roulette < w
                gained = dr.select(play & survive, gained + (roulette - w), gained)
                killed = play & ~survive
                w = dr.select(play & survive, roulette, w)
            truncated = scatter & (n >= cfg.max_events) & ~killed
            dead = real & ~scatter

            # Which face: the cube's normal at the exit point (dominant axis and its sign).
            nrm = si.n
            ax, ay, az = dr.abs(nrm.x), dr.abs(nrm.y), dr.abs(nrm.z)
            valid = si.is_valid()
            fx = dr.select(valid, nrm.x, ray.d.x)
            fy = dr.select(valid, nrm.y, ray.d.y)
            fz = dr.select(valid, nrm.z, ray.d.z)
            ax = dr.select(valid, ax, dr.abs(fx))
            ay = dr.select(valid, ay, dr.abs(fy))
            az = dr.select(valid, az, dr.abs(fz))
            face = dr.select(
                (ax >= ay) & (ax >= az),
                dr.select(fx < 0, UInt32(0), UInt32(1)),
                dr.select(
                    ay >= az, dr.select(fy < 0, UInt32(2), UInt32(3)), dr.select(fz < 0, UInt32(4), UInt32(5))
                ),
            )
            end = dr.select(escape, face, end)
            end = dr.select(killed, UInt32(_END_KILLED), end)
            end = dr.select(truncated, UInt32(_END_TRUNCATED), end)
            end = dr.select(dead, UInt32(_END_ABSORBED), end)
            alive = alive & ~(escape | killed | truncated | dead)
            return ray, w, n, alive, end, absorbed, gained, smp

        zeros = dr.zeros(Float, count)
        state = (
            ray,
            dr.select(entered, w0, 0.0),
            dr.zeros(UInt32, count),
            Bool(entered),
            dr.select(entered, UInt32(_END_ALIVE), UInt32(0)),
            Float(zeros),
            Float(zeros),
            sampler,
        )
        ray, w, n, _alive, end, absorbed, gained, _ = dr.while_loop(
            state, lambda *s: s[3], body, label="mspsf mitsuba light tracer"
        )
        dr.eval(w, n, end, absorbed, gained, w0, *targets.values())

        w0_np = w0.numpy().astype(np.float64)
        if not np.allclose(w0_np, 1.0, rtol=1e-5):  # pragma: no cover - the scene's normalisation
            raise RuntimeError(f"emitter weight per photon is {w0_np.mean():.6g}, expected 1 (unit power)")
        # Photons that missed the entry face (never expected) count as leaving through x-.
        w_np = np.where(entered.numpy(), w.numpy().astype(np.float64), w0_np)
        end_np = end.numpy()
        n_np = n.numpy().astype(np.int64)
        # The same accumulator layout as the custom engine, so TankResult.from_sums reads both.
        acc = np.zeros(ACC_SIZE)
        acc[ACC_EVENTS] = n_np.sum()
        for i in range(len(FACES)):
            acc[ACC_FACE + i] = w_np[end_np == i].sum()
        acc[ACC_KILLED] = w_np[end_np == _END_KILLED].sum()
        acc[ACC_GAINED] = gained.numpy().astype(np.float64).sum()
        acc[ACC_ABSORBED] = absorbed.numpy().astype(np.float64).sum()
        acc[ACC_TRUNC_N] = np.count_nonzero(end_np == _END_TRUNCATED)
        acc[ACC_TRUNC_W] = w_np[end_np == _END_TRUNCATED].sum()
        acc[ACC_DONE] = count
        out = {"acc": acc}
        for key, value in targets.items():
            out[key] = value.numpy().astype(np.float64) / (VIEW_FIXED if key == "side_view" else FIXED)
        return out
