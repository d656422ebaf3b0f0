"""The photon Monte Carlo engine: one Dr.Jit kernel per batch of photons.

The walk (lengths in mm, coefficients in 1/mm): a photon enters at x = 0 (uniformly on the beam
disk) travelling along +x with weight 1; it flies an exponential distance with the extinction
``c = a + b`` (in a heterogeneous tank, with the majorant ``c_max = (C_abs + C_sca) max rho`` and
delta tracking: a tentative collision at x is real with probability ``rho(x) / max rho``, else the
photon flies on unchanged); a photon whose flight crosses a wall is gone (index-matched walls) and
is recorded by that face. At a real collision the weight is multiplied by the albedo ``b / c`` (the
rest is absorbed) and the direction is drawn from the phase function. Below the roulette weight a
photon survives with probability ``w / roulette`` and weight ``roulette`` (unbiased Russian
roulette). A photon still walking after ``max_events`` scattering events is stopped, counted as
truncated, and its weight reported.

Kernel structure: a symbolic ``dr.while_loop`` over a fixed set of lanes; a lane whose photon ends
takes the next photon of the batch from an atomic counter and starts it in the same loop, so the
SIMD packets (LLVM) or warps (CUDA) stay busy however unequal the photons' walks are. Each
photon's random stream is seeded from its index in the batch and the batch's key (a hash of
``(seed, batch)``), so which lane walks which photon does not matter. Tallies are accumulated in
64-bit fixed point (``value * 2**32`` rounded, summed as unsigned integers): integer sums do not
depend on the order of the atomic updates, so the same seed gives bit-identical tallies on the same
backend, and nothing saturates the way float32 sums do. Each batch's integers are converted to
float64 and summed on the host.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from mspsf.backend import require_backend
from mspsf.mc.run_args import RunArguments, TruncationWarning, check_int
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
    MAX_BINS,
    RADIAL_TALLIES,
    ResolvedGrid,
)
from mspsf.scene import HenyeyGreenstein, Isotropic, Tank

__all__ = ["DEFAULT_BATCH", "MAX_BATCH", "run_custom"]

DEFAULT_BATCH = 1 << 22
"""Photons per batch (one kernel launch). Memory does not depend on it (the lanes are fixed);
it bounds the 64-bit fixed-point sums and sets how often progress is reported."""

MAX_BATCH = 1 << 24

FIXED = float(2**32)
"""Fixed-point scale of the weight tallies: a contribution w is added as round(w * 2**32)."""

VIEW_FIXED = float(2**28)
"""Fixed-point scale of the side view (its contributions carry a phase-function factor up to ~15/sr
for g = 0.9, so fewer fractional bits leave more headroom)."""


@dataclass(frozen=True)
class RunConfig:
    """Everything the kernel needs besides the tank: validated parameters of one run."""

    tallies: frozenset[str]
    grid: ResolvedGrid
    cos_max: float | None
    max_events: int
    roulette: float
    batch_size: int
    lanes: int
    backend: str
    filter_angles: tuple[float | None, ...] = ()
    filter_cosines: tuple[float | None, ...] = ()


def _default_lanes(backend: str) -> int:
    if backend == "cuda":
        return 1 << 18
    import drjit as dr

    return max(1, dr.thread_count()) * (1 << 14)


def run_custom(args: RunArguments, backend: str | None, progress: bool, lanes: int | None = None):
    """This module's walk of a validated run (:func:`mspsf.mc.simulate` checks the arguments and
    dispatches here); ``lanes`` photons are walked concurrently (default 16384 per CPU thread on
    LLVM, 2**18 on CUDA). Returns a :class:`~mspsf.mc.TankResult`.
    """
    if args.tank.density is not None and args.tallies & set(RADIAL_TALLIES):
        raise ValueError(
            f"tallies = {sorted(args.tallies & set(RADIAL_TALLIES))!r} need a homogeneous tank (they use the "
            "beam's symmetry about its axis); use the slab tallies 'slice' and 'fluence' with a density grid"
        )
    filter_bins = len(args.filter_angles) * args.grid.nz * args.grid.nx
    if filter_bins > MAX_BINS:
        raise ValueError(
            f"filter_angles = {args.filter_angles!r} give {filter_bins:.3g} slice_filters bins; valid: at "
            f"most {MAX_BINS:.3g} (fewer filters or larger dx, dz)"
        )
    if lanes is not None:
        lanes = check_int("lanes", lanes, 1, 1 << 24)
    name = require_backend(backend)
    config = RunConfig(
        tallies=args.tallies,
        grid=args.grid,
        cos_max=args.cos_max,
        max_events=args.max_events,
        roulette=args.roulette,
        batch_size=args.batch_size,
        lanes=lanes if lanes is not None else _default_lanes(name),
        backend=name,
        filter_angles=args.filter_angles,
        filter_cosines=args.filter_cosines,
    )
    return _run(args.tank, args.photons, args.seed, args.max_angle, config, progress)


def _run(tank: Tank, photons: int, seed: int, max_angle: float | None, config: RunConfig, progress: bool):
    from mspsf.mc.result import TankResult
    from mspsf.mc.sampling import seed_key

    kernel = _Kernel(tank, config)
    totals: dict[str, np.ndarray] = {}
    batches = -(-photons // config.batch_size)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=photons, unit="photon", unit_scale=True, desc="mspsf mc")
    start = time.perf_counter()
    events = 0
    try:
        for batch in range(batches):
            count = min(config.batch_size, photons - batch * config.batch_size)
            out = kernel.run(count, seed_key(seed, batch))
            for key, value in out.items():
                if key in totals:
                    totals[key] += value
                else:
                    totals[key] = value
            events += int(out["acc"][ACC_EVENTS])
            if bar is not None:
                elapsed = time.perf_counter() - start
                bar.update(count)
                bar.set_postfix(events_per_s=f"{events / max(elapsed, 1e-9):.3g}")
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - start
    result = TankResult.from_sums(tank, photons, seed, max_angle, config, totals, seconds, kernel.c_major)
    if result.truncated_photons > 0:
        warnings.warn(
            f"{result.truncated_photons} of {photons} photons reached max_events = {config.max_events} "
            f"(weight {result.truncated_weight:.3g} per launched photon); raise max_events "
            "(simulate(max_events=...), mspsf mc --max-events)",
            TruncationWarning,
            stacklevel=3,
        )
    return result


def _narrowest_first(cosines: tuple[float | None, ...]) -> list[int]:
    """The indices of the ``slice_filters`` filters from the narrowest (largest cosine) to the widest,
    the unfiltered one (None) last: the order of the kernel's classes."""
    return sorted(range(len(cosines)), key=lambda k: 2.0 if cosines[k] is None else -cosines[k])


def _filter_images(classes: np.ndarray, cosines: tuple[float | None, ...]) -> np.ndarray:
    """The ``slice_filters`` sums of each filter, in the order of ``cosines``, from the kernel's sums by
    class (class j: events whose narrowest passed filter is the j-th of :func:`_narrowest_first`). Each
    filter's sum is the integer sum of its classes and the narrower ones, so it equals a run with that
    filter alone."""
    cumulative = np.cumsum(classes.reshape(len(cosines), -1), axis=0, dtype=np.uint64)
    images = np.empty_like(cumulative)
    images[_narrowest_first(cosines)] = cumulative
    return images.ravel()


class _Kernel:
    """Builds and launches the walk of one batch; holds the constants of a run."""

    def __init__(self, tank: Tank, config: RunConfig) -> None:
        import drjit as dr

        if config.backend == "cuda":
            import drjit.cuda as m
        else:
            import drjit.llvm as m
        self.dr, self.m = dr, m
        self.tank, self.config = tank, config
        medium = tank.medium
        extinction = medium.absorption + medium.scattering
        self.albedo = medium.scattering / extinction if extinction > 0 else 0.0
        if tank.density is None:
            self.c_major = extinction
            self.density = None
        else:
            rho = np.asarray(tank.density.values, dtype=np.float64)
            rho_max = float(rho.max())
            self.c_major = extinction * rho_max
            if self.c_major > 0:
                norm = rho / rho_max
                gx, gy, gz = rho.shape
                self.density = m.Float(np.ascontiguousarray(norm, dtype=np.float32).ravel())
                # Optical depth (in units of rho / rho_max times mm) from the top (+y) face of
                # each voxel to the +y wall, for the side view's transmittance.
                step = tank.width / gy
                above = np.cumsum(norm[:, ::-1, :], axis=1)[:, ::-1, :] - norm
                self.above = m.Float(np.ascontiguousarray(above * step, dtype=np.float32).ravel())
                self.grid_shape = (gx, gy, gz)
            else:
                self.density = None
        phase = medium.phase
        if not isinstance(phase, (HenyeyGreenstein, Isotropic)):
            raise ValueError(f"phase = {phase!r} is not supported")
        self.phase = phase
        self.expand = config.backend == "llvm"

    def _mode(self, size: int):
        dr = self.dr
        if not self.expand:
            return dr.ReduceMode.Auto
        # Per-thread copies (no atomics) while they stay small, else packet-local pre-reduction.
        if size * 8 * max(1, dr.thread_count()) <= (1 << 30):
            return dr.ReduceMode.Expand
        return dr.ReduceMode.Local

    def _track_length(self, targets, modes, origin, direction, length, w, order, fixed) -> None:
        """Track-length score of the filtered scattering-event density for one flight segment.

        A flight whose direction passes the filter adds ``b * w * piece`` to every (order, r, x) bin
        it crosses, ``piece`` its length inside the bin (mm): the expected scattered weight per mm of
        flight is b w (events at rate c, each keeping b / c of the weight), so the score has the
        collision score's expectation, and every filtered flight crossing a bin contributes to it.
        The segment ``origin + t direction``, ``0 <= t < length``, is followed bin by bin: the next
        boundary is the nearer of the next x plane and the next cylinder ``r = i dr`` (roots of
        ``a t^2 + 2 q t + r0^2 = R^2``, ``a = dy^2 + dz^2``, ``q = y dy + z dz``, in their
        cancellation-free forms). An inner cylinder can only be met while the distance to the axis
        decreases (``a t < -q``), which keeps the stepping robust in float32.
        """
        dr, m = self.dr, self.m
        Float, UInt32, Int32 = m.Float, m.UInt32, m.Int32
        grid, cfg = self.config.grid, self.config
        ox, oy, oz = origin
        dx, dy, dz = direction
        a = dr.fma(dy, dy, dz * dz)
        q = dr.fma(oy, dy, oz * dz)
        r0sq = dr.fma(oy, oy, oz * oz)
        lateral = a > 1e-12
        inv_a = dr.select(lateral, dr.rcp(dr.maximum(a, 1e-12)), 0.0)
        along = dr.abs(dx) > 1e-12
        inv_dx = dr.select(along, dr.rcp(dx), 0.0)
        ir = Int32(dr.minimum(dr.sqrt(r0sq) * (1.0 / grid.dr), float(grid.nr)))
        ix = dr.clip(Int32(ox * (1.0 / grid.dx)), 0, grid.nx - 1)
        x_step = dr.select(dx > 0, Int32(1), Int32(-1))
        x_plane = dr.select(dx > 0, Float(1.0), Float(0.0))
        score = w * self.tank.medium.scattering
        width = dr.width(w)
        go = length > 0
        if cfg.cos_max is not None:
            go &= dx >= cfg.cos_max
        t = dr.zeros(Float, width)
        guard = dr.zeros(UInt32, width)
        limit = 4 * (grid.nx + grid.nr) + 16

        def step(t, ir, ix, go, guard):
            tx = dr.select(along, ((Float(ix) + x_plane) * grid.dx - ox) * inv_dx, math.inf)
            r_out = (Float(ir) + 1.0) * grid.dr
            root_out = dr.sqrt(dr.maximum(dr.fma(q, q, -a * (r0sq - r_out * r_out)), 0.0))
            t_out = dr.select(q > 0, (r_out * r_out - r0sq) / (q + root_out), (root_out - q) * inv_a)
            t_out = dr.select(lateral & (ir < grid.nr), t_out, math.inf)
            r_in = Float(ir) * grid.dr
            disc_in = dr.fma(q, q, -a * (r0sq - r_in * r_in))
            t_in = (r0sq - r_in * r_in) / (dr.sqrt(dr.maximum(disc_in, 0.0)) - q)
            inward = lateral & (ir > 0) & (disc_in >= 0) & (q < 0) & (t * a < -q) & (t_in > t)
            t_in = dr.select(inward, t_in, math.inf)
            t_next = dr.minimum(dr.minimum(tx, length), dr.minimum(t_out, t_in))
            piece = dr.maximum(t_next - t, 0.0)
            inside = go & (ir < grid.nr) & (piece > 0)
            cell = order + UInt32(ir) * grid.nx + UInt32(ix)
            dr.scatter_add(
                targets["radial_slice_track_length"],
                fixed(score * piece),
                cell,
                inside,
                mode=modes["radial_slice_track_length"],
            )
            done = t_next >= length
            crossed_x = ~done & (t_next == tx)
            crossed_in = ~done & ~crossed_x & (t_next == t_in)
            crossed_out = ~done & ~crossed_x & ~crossed_in
            ix = dr.select(crossed_x, ix + x_step, ix)
            ir = dr.select(crossed_in, ir - 1, dr.select(crossed_out, ir + 1, ir))
            guard = guard + 1
            go = go & ~done & (ix >= 0) & (ix < grid.nx) & (guard < limit)
            return t_next, ir, ix, go, guard

        dr.while_loop((t, ir, ix, go, guard), lambda t, ir, ix, go, guard: go, step)

    def run(self, count: int, key: tuple[int, int]) -> dict[str, np.ndarray]:
        """Walk ``count`` photons of the batch with keys ``key``; return float64 sums per tally."""
        dr, m = self.dr, self.m
        from mspsf.mc.sampling import free_flight, phase_pdf, sample_direction, tea

        cfg, tank, grid = self.config, self.tank, self.config.grid
        names = cfg.tallies
        lanes = min(cfg.lanes, count)
        Float, UInt32, UInt64, Bool, PCG32 = m.Float, m.UInt32, m.UInt64, m.Bool, m.PCG32
        length, half_w, half_h = tank.length, tank.width / 2, tank.height / 2
        beam_r = tank.beam.radius
        c_major, albedo = self.c_major, self.albedo
        inv_c = 1.0 / c_major if c_major > 0 else math.inf
        hetero = self.density is not None and c_major > 0
        use_escape = "escape" in names
        roulette = cfg.roulette if (albedo < 1.0 and albedo > 0.0) else 0.0

        k0 = dr.opaque(UInt32, key[0])
        k1 = dr.opaque(UInt32, key[1])
        total = dr.opaque(UInt32, count)
        counter = dr.opaque(UInt32, lanes, 1)

        acc = dr.zeros(UInt64, ACC_SIZE)
        targets: dict[str, Any] = {}
        nplane = grid.nz * grid.nx
        if "slice" in names:
            targets["slice"] = dr.zeros(UInt64, nplane)
        if "slice_filters" in names:
            targets["slice_filters"] = dr.zeros(UInt64, len(cfg.filter_cosines) * nplane)
        if "fluence" in names:
            targets["fluence"] = dr.zeros(UInt64, 2 * nplane)
        if "axis" in names:
            targets["axis"] = dr.zeros(UInt64, 2 * grid.nx)
        if "side_view" in names:
            targets["side_view"] = dr.zeros(UInt64, grid.nvz * grid.nvx)
        nradial = grid.nr * grid.nx
        if "radial" in names:
            targets["radial_slice"] = dr.zeros(UInt64, 2 * nradial)
            targets["radial_fluence"] = dr.zeros(UInt64, 2 * nradial)
        if "radial_track_length" in names:
            targets["radial_slice_track_length"] = dr.zeros(UInt64, 2 * nradial)
        modes = {k: self._mode(dr.width(v)) for k, v in targets.items()}
        acc_mode = self._mode(ACC_SIZE)

        def fixed(value, scale=FIXED):
            return UInt64(dr.fma(value, scale, 0.5))

        def new_photon(index):
            """Seeded RNG and entry point of photon ``index`` of the batch."""
            v0, v1 = tea(index, k0)
            rng = PCG32()
            rng.seed(UInt64(v0) | (UInt64(k1) << 32), UInt64(v1))
            if beam_r > 0:
                r = dr.sqrt(rng.next_float32()) * beam_r
                s, c = dr.sincos(rng.next_float32() * (2 * math.pi))
                y, z = r * c, r * s
            else:
                y = dr.zeros(Float, dr.width(index))
                z = dr.zeros(Float, dr.width(index))
            return rng, y, z

        lane = dr.arange(UInt32, lanes)
        rng0, y0, z0 = new_photon(lane)
        zeros = dr.zeros(Float, lanes)
        state: dict[str, Any] = {
            "px": Float(zeros),
            "py": Float(y0),
            "pz": Float(z0),
            "dx": zeros + 1.0,
            "dy": Float(zeros),
            "dz": Float(zeros),
            "w": zeros + 1.0,
            "n": dr.zeros(UInt32, lanes),
            "rng": rng0,
            "alive": dr.full(Bool, True, lanes),
        }
        if use_escape:
            state["absorbed"] = Float(zeros)

        def body(s):
            s = dict(s)
            rng = s["rng"]
            px, py, pz, dx, dy, dz, w, n = (s[k] for k in ("px", "py", "pz", "dx", "dy", "dz", "w", "n"))
            # Free flight and the distance to the wall along the direction of flight.
            if c_major > 0:
                t = free_flight(rng.next_float32(), inv_c)
            else:
                t = dr.full(Float, math.inf, lanes)
            tx = dr.select(dx >= 0, length - px, px) / dr.maximum(dr.abs(dx), 1e-30)
            ty = (half_w - dr.mulsign(py, dy)) / dr.maximum(dr.abs(dy), 1e-30)
            tz = (half_h - dr.mulsign(pz, dz)) / dr.maximum(dr.abs(dz), 1e-30)
            t_exit = dr.minimum(tx, dr.minimum(ty, tz))
            escape = t >= t_exit
            collide = ~escape
            if names & set(RADIAL_TALLIES):
                order = dr.select(n > 0, UInt32(nradial), UInt32(0))
            if "radial_track_length" in names:
                self._track_length(
                    targets, modes, (px, py, pz), (dx, dy, dz), dr.minimum(t, t_exit), w, order, fixed
                )
            px, py, pz = dr.fma(dx, t, px), dr.fma(dy, t, py), dr.fma(dz, t, pz)
            if "radial" in names:
                rbin = UInt32(dr.sqrt(dr.fma(py, py, pz * pz)) * (1.0 / grid.dr))
                xbin = UInt32(px * (1.0 / grid.dx))
                radial_cell = order + rbin * grid.nx + xbin
                in_radial = collide & (rbin < grid.nr) & (xbin < grid.nx)
                dr.scatter_add(
                    targets["radial_fluence"], fixed(w), radial_cell, in_radial, mode=modes["radial_fluence"]
                )
            if hetero:
                gx, gy, gz = self.grid_shape
                ix = dr.clip(m.Int32(px * (gx / length)), 0, gx - 1)
                iy = dr.clip(m.Int32((py + half_w) * (gy / tank.width)), 0, gy - 1)
                iz = dr.clip(m.Int32((pz + half_h) * (gz / tank.height)), 0, gz - 1)
                voxel = UInt32((ix * gy + iy) * gz + iz)
                rho = dr.gather(Float, self.density, voxel, collide)
                real = collide & (rng.next_float32() < rho)
            else:
                real = collide

            # Laser-plane and axis tallies at every (tentative) collision: weight / c_major.
            if names & {"fluence", "slice", "slice_filters"}:
                bx = UInt32(px * (1.0 / grid.dx))
                bzf = dr.floor((pz - grid.z0) * (1.0 / grid.dz))
                in_plane = (
                    collide & (dr.abs(py) < grid.dy / 2) & (bzf >= 0) & (bzf < grid.nz) & (bx < grid.nx)
                )
                cell = UInt32(bzf) * grid.nx + bx
                if "fluence" in names:
                    offset = dr.select(n > 0, nplane, 0)
                    dr.scatter_add(
                        targets["fluence"], fixed(w), cell + offset, in_plane, mode=modes["fluence"]
                    )
            if "axis" in names:
                bx_axis = UInt32(px * (1.0 / grid.dx))
                on_axis = collide & (dr.fma(py, py, pz * pz) < grid.axis_radius**2) & (bx_axis < grid.nx)
                offset = dr.select(n > 0, grid.nx, 0)
                dr.scatter_add(targets["axis"], fixed(w), bx_axis + offset, on_axis, mode=modes["axis"])

            w_scattered = w * albedo
            if use_escape:
                s["absorbed"] = dr.select(real, s["absorbed"] + (w - w_scattered), s["absorbed"])
            if albedo > 0:
                # Scattering events: the paper's slice estimator and the side view, then a new direction.
                if "slice" in names:
                    keep = in_plane & real
                    if cfg.cos_max is not None:
                        keep &= dx >= cfg.cos_max
                    dr.scatter_add(targets["slice"], fixed(w_scattered), cell, keep, mode=modes["slice"])
                if "slice_filters" in names:
                    # One score per event, in the class of the narrowest filter it passes; the host's
                    # cumulative sum over the classes makes each filter's image (_filter_images).
                    ordered = [cfg.filter_cosines[k] for k in _narrowest_first(cfg.filter_cosines)]
                    finite = [cos_k for cos_k in ordered if cos_k is not None]
                    fails = dr.zeros(UInt32, lanes)
                    for cos_k in finite:
                        fails += dr.select(dx >= cos_k, UInt32(0), UInt32(1))
                    keep_any = in_plane & real
                    if len(finite) == len(ordered):  # no unfiltered filter: an event failing all is dropped
                        keep_any &= fails < len(finite)
                    dr.scatter_add(
                        targets["slice_filters"],
                        fixed(w_scattered),
                        cell + fails * nplane,
                        keep_any,
                        mode=modes["slice_filters"],
                    )
                if "radial" in names:
                    keep_radial = in_radial & real
                    if cfg.cos_max is not None:
                        keep_radial &= dx >= cfg.cos_max
                    dr.scatter_add(
                        targets["radial_slice"],
                        fixed(w_scattered),
                        radial_cell,
                        keep_radial,
                        mode=modes["radial_slice"],
                    )
                if "side_view" in names:
                    vx = UInt32(px * (1.0 / grid.view_dx))
                    vzf = dr.floor((pz - grid.view_z0) * (1.0 / grid.view_dz))
                    seen = real & (vzf >= 0) & (vzf < grid.nvz) & (vx < grid.nvx)
                    if hetero:
                        top = (m.Float(iy) + 1.0) * (tank.width / gy) - half_w
                        depth = dr.fma(rho, top - py, dr.gather(Float, self.above, voxel, seen)) * c_major
                    else:
                        depth = (half_w - py) * c_major
                    radiance = w_scattered * phase_pdf(self.phase, dy) * dr.exp(-depth)
                    pixel = UInt32(vzf) * grid.nvx + vx
                    dr.scatter_add(
                        targets["side_view"],
                        fixed(radiance, VIEW_FIXED),
                        pixel,
                        seen,
                        mode=modes["side_view"],
                    )
                ndx, ndy, ndz = sample_direction(
                    self.phase, (dx, dy, dz), rng.next_float32(), rng.next_float32()
                )
                dx, dy, dz = dr.select(real, ndx, dx), dr.select(real, ndy, dy), dr.select(real, ndz, dz)
                w = dr.select(real, w_scattered, w)
                n = dr.select(real, n + 1, n)
                absorbed_all = dr.zeros(Bool, lanes)
            else:
                # No scattering (b = 0): a real collision absorbs the whole photon.
                # (its weight was added to "absorbed" above, as w - w * albedo = w).
                absorbed_all = Bool(real)
                w = dr.select(real, 0.0, w)
            s.update(px=px, py=py, pz=pz, dx=dx, dy=dy, dz=dz, w=w, n=n, rng=rng)

            killed = dr.zeros(Bool, lanes)
            if roulette > 0:
                play = real & (w < roulette)

                def roulette_fn(s, play):
                    s = dict(s)
                    survive = s["rng"].next_float32() * roulette < s["w"]
                    gained = play & survive
                    if use_escape:
                        dr.scatter_add(acc, fixed(roulette - s["w"]), ACC_GAINED, gained, mode=acc_mode)
                    s["w"] = dr.select(gained, roulette, s["w"])
                    return s, play & ~survive

                s, killed = dr.if_stmt(
                    (s, play), play, roulette_fn, lambda s, play: (s, dr.zeros(Bool, lanes))
                )

            truncated = real & (s["n"] >= cfg.max_events) & ~killed
            ended = escape | killed | truncated | absorbed_all

            def finish(s):
                """Record the photons that ended and start the next photons of the batch in their lanes."""
                s = dict(s)
                dr.scatter_add(acc, UInt64(s["n"]), ACC_EVENTS, ended, mode=acc_mode)
                dr.scatter_add(acc, UInt64(1), ACC_DONE, ended, mode=acc_mode)
                dr.scatter_add(acc, UInt64(1), ACC_TRUNC_N, truncated, mode=acc_mode)
                dr.scatter_add(acc, fixed(s["w"]), ACC_TRUNC_W, truncated, mode=acc_mode)
                if use_escape:
                    face = dr.select(
                        tx <= dr.minimum(ty, tz),
                        dr.select(dx < 0, UInt32(0), UInt32(1)),
                        dr.select(
                            ty <= tz,
                            dr.select(s["dy"] < 0, UInt32(2), UInt32(3)),
                            dr.select(s["dz"] < 0, UInt32(4), UInt32(5)),
                        ),
                    )
                    slot = dr.select(escape, face + ACC_FACE, UInt32(ACC_KILLED))
                    dr.scatter_add(acc, fixed(s["w"]), slot, escape | killed, mode=acc_mode)
                    dr.scatter_add(acc, fixed(s["absorbed"]), ACC_ABSORBED, ended, mode=acc_mode)
                index = dr.scatter_inc(counter, UInt32(0), ended)
                start = ended & (index < total)
                rng, y, z = new_photon(index)
                s["rng"].state = dr.select(start, rng.state, s["rng"].state)
                s["rng"].inc = dr.select(start, rng.inc, s["rng"].inc)
                s["px"] = dr.select(start, 0.0, s["px"])
                s["py"] = dr.select(start, y, s["py"])
                s["pz"] = dr.select(start, z, s["pz"])
                s["dx"] = dr.select(start, 1.0, s["dx"])
                s["dy"] = dr.select(start, 0.0, s["dy"])
                s["dz"] = dr.select(start, 0.0, s["dz"])
                s["w"] = dr.select(start, 1.0, s["w"])
                s["n"] = dr.select(start, 0, s["n"])
                if use_escape:
                    s["absorbed"] = dr.select(start, 0.0, s["absorbed"])
                s["alive"] = ~ended | start
                return (s,)

            (s,) = dr.if_stmt((s,), ended, finish, lambda s: (s,))
            return (s,)

        dr.while_loop((state,), lambda s: s["alive"], body)
        out_vars = [acc, *targets.values()]
        dr.eval(*out_vars)
        out = {"acc": acc.numpy().astype(np.float64)}
        for key_, value in targets.items():
            sums = value.numpy()
            if key_ == "slice_filters":
                sums = _filter_images(sums, cfg.filter_cosines)
            out[key_] = sums.astype(np.float64) / (VIEW_FIXED if key_ == "side_view" else FIXED)
        # Counts are plain integers; weights are fixed point.
        weights = [ACC_FACE + i for i in range(len(FACES))] + [
            ACC_KILLED,
            ACC_GAINED,
            ACC_ABSORBED,
            ACC_TRUNC_W,
        ]
        out["acc"][weights] /= FIXED
        done = int(acc.numpy()[ACC_DONE])
        if done != count:  # pragma: no cover - a kernel bug, never expected
            raise RuntimeError(f"batch finished {done} photons of {count}")
        return out
