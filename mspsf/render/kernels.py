"""Dr.Jit kernels of the renderer: light columns (Algorithm 1), single and multiple scattering.

Everything here runs as symbolic Dr.Jit loops (``dr.while_loop``) over one lane per camera sample
(or per voxel), in float32, on the LLVM backend (CPU) or CUDA with the same code. Lookups into the
volumes are explicit gathers: nearest-voxel for the density (as :class:`mspsf.scene.DensityGrid`
defines it and as the Mitsuba reference's ``gridvolume`` with ``filter_type = "nearest"``), and
trilinear on cell-centred grids (clamped at the edges) for the light volumes and the pyramid, whose
levels have different sizes and are stored in one flat array so that every lane can pick its own
level. Inputs and outputs cross to the host as numpy arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mspsf.backend import require_backend
from mspsf.render.scene import DirectionalLight, PointLight, RenderScene, SpotLight

__all__ = ["Kernels", "pixel_strata"]

_TINY_DIR = 1e-9  # direction components below this are replaced (slab tests divide by them)


def _module(backend: str | None) -> Any:
    name = require_backend(backend)
    if name == "cuda":
        import drjit.cuda as m
    else:
        import drjit.llvm as m
    return m


def pixel_strata(spp: int) -> tuple[int, int]:
    """The ``nx`` x ``ny`` = ``spp`` strata of a pixel: ``nx`` the largest divisor of ``spp`` up to its
    square root (4: 2 x 2, 8: 2 x 4, a prime: 1 x spp, stratified in y only)."""
    nx = max(d for d in range(1, math.isqrt(spp) + 1) if spp % d == 0)
    return nx, spp // nx


@dataclass
class GridSpec:
    """A cell-centred grid: voxel (i, j, k) has centre ``origin + (i + 0.5, j + 0.5, k + 0.5) h``."""

    origin: tuple[float, float, float]
    h: float
    dims: tuple[int, int, int]

    def centres(self) -> np.ndarray:
        """The voxel centres (3 x dims, mm)."""
        axes = [self.origin[i] + (np.arange(self.dims[i]) + 0.5) * self.h for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=0)


class Kernels:
    """The renderer's Dr.Jit code for one scene on one backend."""

    def __init__(self, scene: RenderScene, backend: str | None = None) -> None:
        import drjit as dr

        self.dr = dr
        self.m = _module(backend)
        self.scene = scene
        m = self.m
        rho = np.asarray(scene.density_array(), dtype=np.float32)
        self.rho_dims = rho.shape
        self.rho = m.Float(np.ascontiguousarray(rho).ravel())
        self.box_min = np.array(scene.box_min)
        self.box_max = np.array(scene.box_max)
        self.cell = (self.box_max - self.box_min) / np.array(rho.shape)
        self.c_abs = scene.medium.absorption
        self.c_sca = scene.medium.scattering
        self.c_ext = self.c_abs + self.c_sca

    # ---------------------------------------------------------------- geometry helpers
    def vec(self, v: Any) -> Any:
        return self.m.Array3f(float(v[0]), float(v[1]), float(v[2]))

    def _safe_inv(self, d: Any) -> Any:
        dr, m = self.dr, self.m
        comps = []
        for i in range(3):
            c = d[i]
            c = dr.select(dr.abs(c) < _TINY_DIR, dr.select(c < 0, -_TINY_DIR, _TINY_DIR), c)
            comps.append(1.0 / c)
        return m.Array3f(*comps)

    def slab(self, o: Any, inv_d: Any, lo: Any, hi: Any) -> tuple[Any, Any]:
        """Entry and exit parameters of the ray ``o + t d`` through the box [lo, hi]."""
        dr = self.dr
        t0 = (self.vec(lo) - o) * inv_d
        t1 = (self.vec(hi) - o) * inv_d
        tn = dr.minimum(t0, t1)
        tf = dr.maximum(t0, t1)
        return dr.maximum(dr.maximum(tn[0], tn[1]), tn[2]), dr.minimum(dr.minimum(tf[0], tf[1]), tf[2])

    def first_occluder(self, o: Any, inv_d: Any, t_max: Any) -> Any:
        """Parameter of the first occluder hit in [0, t_max] (t_max if none)."""
        dr = self.dr
        t_hit = self.m.Float(t_max)
        for occ in self.scene.occluders:
            tn, tf = self.slab(o, inv_d, occ.min, occ.max)
            hit = (tf >= dr.maximum(tn, 0.0)) & (tn < t_hit)
            t_hit = dr.select(hit, dr.maximum(tn, 0.0), t_hit)
        return t_hit

    def visible(self, o: Any, d: Any, length: Any) -> Any:
        """1 where the segment ``o + t d``, 0 < t < length, misses every occluder, else 0."""
        dr = self.dr
        inv_d = self._safe_inv(d)
        vis = self.m.Float(1.0)
        for occ in self.scene.occluders:
            tn, tf = self.slab(o, inv_d, occ.min, occ.max)
            hit = (tf >= dr.maximum(tn, 0.0)) & (tn < length)
            vis = dr.select(hit, 0.0, vis)
        return vis

    def density(self, p: Any) -> Any:
        """Nearest-voxel density at ``p`` (0 outside the box)."""
        dr, m = self.dr, self.m
        nx, ny, nz = self.rho_dims
        rel = [(p[i] - float(self.box_min[i])) * float(1.0 / self.cell[i]) for i in range(3)]
        inside = (rel[0] >= 0) & (rel[0] < nx) & (rel[1] >= 0) & (rel[1] < ny) & (rel[2] >= 0) & (rel[2] < nz)
        if nx * ny * nz == 1:
            return dr.select(inside, float(self.rho[0]), 0.0)
        ix = m.UInt32(dr.clip(m.Int32(dr.floor(rel[0])), 0, nx - 1))
        iy = m.UInt32(dr.clip(m.Int32(dr.floor(rel[1])), 0, ny - 1))
        iz = m.UInt32(dr.clip(m.Int32(dr.floor(rel[2])), 0, nz - 1))
        return dr.gather(m.Float, self.rho, (ix * ny + iy) * nz + iz, inside)

    def trilinear(
        self, data: Any, p: Any, origin: Any, h: Any, dims: tuple[Any, Any, Any], offset: Any = 0
    ) -> Any:
        """Trilinear lookup at ``p`` of a cell-centred grid stored flat (C order) from ``offset``.

        ``h``, ``dims`` and ``offset`` may be per-lane arrays (pyramid levels); clamped at the edges.
        """
        dr, m = self.dr, self.m
        idx0, frac = [], []
        for i in range(3):
            n = dims[i]
            u = (p[i] - float(origin[i])) / h - 0.5
            u = dr.clip(u, 0.0, m.Float(n) - 1.0)
            i0 = dr.minimum(m.UInt32(dr.floor(u)), dr.maximum(m.UInt32(n), 2) - 2)
            f = dr.clip(u - m.Float(i0), 0.0, 1.0)
            idx0.append(i0)
            frac.append(f)
        ny, nz = m.UInt32(dims[1]), m.UInt32(dims[2])
        step = [dr.minimum(m.UInt32(dims[i]) - 1, 1) for i in range(3)]  # 0 on a 1-voxel axis
        result = m.Float(0.0)
        for cx in (0, 1):
            for cy in (0, 1):
                for cz in (0, 1):
                    w = (frac[0] if cx else 1.0 - frac[0]) * (frac[1] if cy else 1.0 - frac[1])
                    w = w * (frac[2] if cz else 1.0 - frac[2])
                    ix = idx0[0] + (step[0] if cx else 0)
                    iy = idx0[1] + (step[1] if cy else 0)
                    iz = idx0[2] + (step[2] if cz else 0)
                    result += w * dr.gather(m.Float, data, offset + (ix * ny + iy) * nz + iz)
        return result

    # ---------------------------------------------------------------- the light
    def light_at(self, light: Any, x: Any) -> tuple[Any, Any, Any]:
        """(unit propagation direction at x, distance to the light, unshadowed irradiance at x).

        Point/spot: ``I f(angle) / r^2`` with r^2 clamped below by ``r_min^2`` (set by the caller
        through ``self.r_min``); directional: the irradiance, distance infinite (1e30).
        """
        dr = self.dr
        if isinstance(light, DirectionalLight):
            zero = 0.0 * x[0]
            d = self.vec(light.direction) + zero
            return d, zero + 1e30, zero + light.irradiance
        delta = x - self.vec(light.position)
        r2 = dr.squared_norm(delta)
        r = dr.sqrt(r2)
        d = delta / dr.maximum(r, 1e-12)
        e = light.intensity / dr.maximum(r2, self.r_min * self.r_min)
        if isinstance(light, SpotLight):
            axis = self.vec(light.direction)
            cos_t = dr.dot(d, axis)
            cutoff, width = math.radians(light.cutoff_angle), math.radians(light.beam_width)
            angle = dr.acos(dr.clip(cos_t, -1.0, 1.0))
            fall = dr.select(angle <= width, 1.0, (cutoff - angle) / (cutoff - width))
            e = e * dr.select(angle < cutoff, fall, 0.0)
        return d, r, e

    r_min = 1e-3

    def columns(self, light: Any, grid: GridSpec) -> dict[str, np.ndarray]:
        """Per voxel centre of ``grid``: column density to the light inside the box (mm, ``int rho ds``),
        the medium path length to it (mm), occluder visibility, the unshadowed irradiance and the
        density (nearest voxel)."""
        dr, m = self.dr, self.m
        nx, ny, nz = grid.dims
        idx = dr.arange(m.UInt32, nx * ny * nz)
        iz = idx % nz
        iy = (idx // nz) % ny
        ix = idx // (nz * ny)
        p = m.Array3f(
            grid.origin[0] + (m.Float(ix) + 0.5) * grid.h,
            grid.origin[1] + (m.Float(iy) + 0.5) * grid.h,
            grid.origin[2] + (m.Float(iz) + 0.5) * grid.h,
        )
        d, dist, irr = self.light_at(light, p)
        to_light = -d
        inv = self._safe_inv(to_light)
        tn, tf = self.slab(p, inv, self.box_min, self.box_max)
        t0 = dr.maximum(tn, 0.0)
        t1 = dr.minimum(tf, dist)
        length = dr.maximum(t1 - t0, 0.0)
        vis = self.visible(p, to_light, dist)
        if self.scene.density is None:
            col = length * float(self.rho[0])
        else:
            step = float(np.min(self.cell)) * 0.5
            n = m.UInt32(dr.ceil(length / step))
            dt = length / dr.maximum(m.Float(n), 1.0)

            def body(i: Any, acc: Any) -> tuple[Any, Any]:
                q = p + to_light * (t0 + (m.Float(i) + 0.5) * dt)
                return i + 1, acc + self.density(q) * dt

            _, col = dr.while_loop((m.UInt32(0), m.Float(0.0)), lambda i, acc: i < n, body)
        zero = 0.0 * p[0]  # broadcast literals to one value per voxel
        out = {"column": col + zero, "s2": length + zero, "visibility": vis + zero, "irradiance": irr + zero,
               "density": self.density(p) + zero}  # fmt: skip
        dr.eval(*out.values())
        return {k: np.asarray(v, dtype=np.float32).reshape(grid.dims) for k, v in out.items()}

    # ---------------------------------------------------------------- camera rays
    def pixel_samples(self, spp: int, seed: int, stratified: bool = True) -> tuple[Any, Any, Any]:
        """Image-plane positions (pixels; x right, y down) of ``spp`` samples per pixel and a per-lane RNG.

        Stratified (the default): sample ``s`` of a pixel lies uniformly in cell ``(s % nx, s // nx)`` of
        the pixel's ``nx`` x ``ny`` strata (:func:`pixel_strata`), so that each pixel's mean is an unbiased
        estimate of its area's mean with one sample per stratum; otherwise uniformly in the whole pixel.
        """
        dr, m = self.dr, self.m
        w, h = self.scene.camera.width, self.scene.camera.height
        n = w * h * spp
        lane = dr.arange(m.UInt32, n)
        pixel = lane // spp
        # the seed is opaque (a kernel input, not a literal): a new seed reuses the compiled kernels
        key = dr.opaque(m.UInt64, (int(seed) * 0x9E3779B97F4A7C15) % 2**64)
        rng = m.PCG32(n, key + m.UInt64(lane))
        nx, ny = pixel_strata(spp) if stratified else (1, 1)
        s = lane % (nx * ny)  # the sample's stratum (0 when unstratified)
        px = m.Float(pixel % w) + (m.Float(s % nx) + rng.next_float32()) / nx
        py = m.Float(pixel // w) + (m.Float(s // nx) + rng.next_float32()) / ny
        return px, py, rng

    def camera_rays(self, spp: int, seed: int, stratified: bool = True) -> tuple[Any, Any, Any]:
        """Origins, unit directions and a per-lane RNG for ``spp`` rays per pixel through
        :meth:`pixel_samples`."""
        dr, m = self.dr, self.m
        cam = self.scene.camera
        w, h = cam.width, cam.height
        px, py, rng = self.pixel_samples(spp, seed, stratified)
        right, up, forward = cam.frame()
        tx = math.tan(math.radians(cam.fov) / 2)
        ty = tx * h / w
        sx = (2.0 * px / w - 1.0) * tx
        sy = (1.0 - 2.0 * py / h) * ty
        d = self.vec(forward) + self.vec(right) * sx + self.vec(up) * sy
        d = dr.normalize(d)
        o = self.vec(cam.origin)
        o = m.Array3f(o[0] + 0 * sx, o[1] + 0 * sx, o[2] + 0 * sx)
        return o, d, rng

    def ray_span(self, o: Any, d: Any) -> tuple[Any, Any, Any]:
        """(t entering the medium box, t leaving it or hitting an occluder/light sphere, t of the first
        opaque hit: an occluder or a reference sphere, 1e30 if none)."""
        dr = self.dr
        inv = self._safe_inv(d)
        tn, tf = self.slab(o, inv, self.box_min, self.box_max)
        t_opaque = self.first_occluder(o, inv, 1e30)
        t_opaque = dr.minimum(t_opaque, self.sphere_hit(o, d)[0])
        t0 = dr.maximum(tn, 0.0)
        t1 = dr.minimum(tf, t_opaque)
        return t0, t1, t_opaque

    def sphere_hit(self, o: Any, d: Any) -> tuple[Any, Any]:
        """(t of the first reference-sphere hit or 1e30, radiance of that sphere or 0)."""
        dr, m = self.dr, self.m
        t_best, radiance = m.Float(1e30), m.Float(0.0)
        for light in self.scene.lights:
            if not isinstance(light, PointLight) or light.reference_radius <= 0:
                continue
            r = light.reference_radius
            oc = o - self.vec(light.position)
            bq = dr.dot(oc, d)
            cq = dr.squared_norm(oc) - r * r
            disc = bq * bq - cq
            sq = dr.safe_sqrt(disc)
            t = dr.select(-bq - sq > 0, -bq - sq, -bq + sq)
            hit = (disc > 0) & (t > 0) & (t < t_best)
            t_best = dr.select(hit, t, t_best)
            radiance = dr.select(hit, light.intensity / (math.pi * r * r), radiance)
        return t_best, radiance

    def phase_pdf(self, cos_t: Any) -> Any:
        """The medium's single-scattering phase function per sr (HG or isotropic): the photon engine's
        (:func:`mspsf.mc.sampling.phase_pdf`)."""
        from mspsf.mc.sampling import phase_pdf  # here: it imports Dr.Jit, which this module loads lazily

        return phase_pdf(self.scene.medium.phase, cos_t)

    def reduce_pixels(self, value: Any, spp: int) -> np.ndarray:
        cam = self.scene.camera
        arr = np.asarray(value, dtype=np.float64).reshape(cam.height, cam.width, spp)
        return arr.mean(axis=2)
