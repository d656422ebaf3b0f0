"""The paper's fast renderer: Algorithm 1 (per-light volumes and pyramid) and Algorithm 2 (marching).

Per light (Algorithm 1, :func:`prepare_light`): on a cubic-voxel grid over the box (``resolution``
voxels along its longest side, voxel size ``h0``), the column density to the light inside the box
``int rho ds`` (mm; ``ell_2 = C_sca * column``, the optical depth ``(C_abs + C_sca) * column``), the
medium path length to the light ``s2`` (mm), and the attenuated light volume
``L = E(x) exp(-c column) V(x)`` (``E`` the unshadowed irradiance, ``I / r^2`` with ``r`` clamped
below at ``h0 / 2`` for point and spot lights, ``V`` the occluders' visibility), then its Gaussian
pyramid (:mod:`mspsf.render.pyramid`) up to the largest width the scene can produce: ``S_max F(ell_max)``
with ``S_max`` twice the box diagonal and ``ell_max = C_sca max(rho) S_max``.

Single scattering (:meth:`Renderer.single`): ray marching with fixed steps ``step`` (mm), one jittered
sample per step (the same jitter offset for all steps of a ray, a fresh one per ray), camera
transmittance accumulated exactly for piecewise-constant density along the steps, the light's
transmittance ``exp(-c column)`` looked up trilinearly in the column volume, occluder shadows tested
exactly, and the irradiance of the light evaluated at the sample.

Multiple scattering (:meth:`Renderer.multiple`, Algorithm 2), per sample ``x_i`` of the camera ray:
``s1`` = path length in the box from the camera (or box entry) to ``x_i``, ``s2`` from the volume,
``ell_1 += b(x_i) step``, ``ell_2`` from the volume, ``ell = ell_1 + ell_2``; the width
``w = (s1 + s2) F(ell)`` from eq. 18 (the model's table); the pyramid looked up at ``x_i`` trilinearly in
the two levels whose widths bracket ``w``, blended with the weight that gives the blend the variance
``w^2`` (levels mix as Gaussians: the mixture's variance is the weighted sum); widths beyond the top
level use the top level. ``theta`` = angle between the light's propagation direction at ``x_i`` and the
direction to the camera; ``P = P_MS(ell, theta)`` from the model's table; curvature
``C = alpha theta^2 / ell`` with ``alpha = 1 / (2 <theta^2>)``; line 13's weight
``exp(-(c/b) ell_1) exp(-C) P`` (as read below), and the contribution ``b(x_i) step * weight * L``.
The next step is the projection of the sphere of radius ``w`` along the light direction onto the ray,
``step_scale * 2 w / sin(phi)`` (``phi`` the angle between ray and light direction, ``sin`` floored
at 0.05), kept between ``step`` and ``max_step``.

How line 13 is read (:class:`MSWeight`; every choice is a switch, so that its effect can be measured):

1. ``light_leg``: the paper's weight is ``exp(-(c/b) ell)`` with the whole ``ell = ell_1 + ell_2``, but
   its light volume is already attenuated along the light leg; applying both counts the light leg's
   extinction twice, so by default the weight uses ``ell_1`` only (``light_leg=True``: literal).
2. ``exclude_single``: the image is ``emission + single + multiple`` with ``single`` from the ray
   marcher, as the paper splits its propagator into direct (unscattered + single) and multiply
   scattered light. Line 13 alone does not exclude single scattering: as ``ell -> 0``, ``P_MS -> P``
   and ``exp(-C)`` lets the forward directions through, so in a thin medium it repeats the single
   scattering around the light. The contribution's factor ``b(x_i) step`` is the event at ``x_i``;
   the other events on the two legs are Poisson with mean ``ell``, and the path is once scattered
   when there are none. By default the weight is multiplied by the probability of at least one
   more, ``1 - e^-ell`` (:func:`higher_order_share`; ``~ ell`` when small, ``-> 1`` when large).
3. ``curvature``: line 12's ``exp(-alpha theta^2 / ell)`` on top of ``P_MS(ell, theta)``, which is
   itself the distribution of the turning angle after ``ell`` events (on by default, as printed).
4. ``camera_leg``: ``"extinction"`` (line 13, ``c/b``) or ``"absorption"`` (``a/b``: scattering out of
   the camera leg is taken as compensated by scattering into it).

``MSWeight.paper()`` is the literal reading (light leg twice, single scattering not excluded).
``emission`` is the reference sphere of a point light with ``reference_radius > 0``, seen directly
through the medium.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mspsf.render.kernels import GridSpec, Kernels
from mspsf.render.pyramid import LightPyramid, build_pyramid
from mspsf.render.scene import RenderScene
from mspsf.render.tables import ELL_MAX, ELL_MIN, ModelTables, model_tables
from mspsf.scene import check_positive

__all__ = [
    "CAMERA_LEGS", "LightData", "MSWeight", "RenderResult", "RenderSettings", "Renderer",
    "higher_order_share", "render",
]  # fmt: skip

CAMERA_LEGS = ("extinction", "absorption")


@dataclass(frozen=True)
class MSWeight:
    """How Algorithm 2's line 13 weight is read (see the module docstring, items 1-4)."""

    light_leg: bool = False
    exclude_single: bool = True
    curvature: bool = True
    camera_leg: str = "extinction"

    def __post_init__(self) -> None:
        if self.camera_leg not in CAMERA_LEGS:
            raise ValueError(f"camera_leg = {self.camera_leg!r}; valid: {', '.join(CAMERA_LEGS)}")

    @classmethod
    def paper(cls) -> MSWeight:
        """Line 13 exactly as printed: light leg attenuated twice, single scattering not excluded."""
        return cls(light_leg=True, exclude_single=False)

    @property
    def label(self) -> str:
        """A short name listing the departures from the default reading."""
        parts = [
            name
            for name, on in (
                ("light leg twice", self.light_leg),
                ("single kept", not self.exclude_single),
                ("no curvature", not self.curvature),
                ("camera leg absorption", self.camera_leg == "absorption"),
            )
            if on
        ]
        return ", ".join(parts) or "default"


@dataclass(frozen=True)
class RenderSettings:
    """How to render. Lengths in mm.

    resolution: light-volume voxels along the box's longest side (>= 2).
    spp: camera samples per pixel (>= 1). seed: integer seed of the jitter.
    step: single-scattering step and the smallest multiple-scattering step; None: half the smaller
        of the density voxel and the light voxel.
    step_scale: factor on the multiple-scattering step (the projected blur width), > 0.
    max_step: largest multiple-scattering step; None: a quarter of the box diagonal.
    multiple: compute multiple scattering (Algorithm 2). ms_weight: how line 13 is read (:class:`MSWeight`).
    all_levels: build the pyramid down to one voxel instead of stopping at the scene's largest width
        (for measuring what the cut saves).
    light_skip: skip a light that reaches no medium (see :meth:`Renderer.render`).
    ms_skip: skip a light's multiple scattering when :func:`higher_order_share` at the largest number
        of events a path from that light can collect is below this (0: never skip; only with
        ``ms_weight.exclude_single``, which makes the term that small in thin media).
    backend: "llvm" or "cuda" (None: ``$MSPSF_BACKEND`` or llvm).
    """

    resolution: int = 64
    spp: int = 4
    seed: int = 0
    step: float | None = None
    step_scale: float = 1.0
    max_step: float | None = None
    multiple: bool = True
    ms_weight: MSWeight = field(default_factory=MSWeight)
    all_levels: bool = False
    light_skip: bool = True
    ms_skip: float = 0.01
    backend: str | None = None

    def __post_init__(self) -> None:
        for name, lo in (("resolution", 2), ("spp", 1), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
                raise ValueError(f"{name} = {value!r}; valid: an integer >= {lo}")
        if self.resolution > 1024:
            raise ValueError(f"resolution = {self.resolution!r}; valid: an integer from 2 to 1024")
        if self.step is not None:
            check_positive("step", self.step, "mm")
        if self.max_step is not None:
            check_positive("max_step", self.max_step, "mm")
        check_positive("step_scale", self.step_scale)
        if not 0.0 <= self.ms_skip < 1.0:
            raise ValueError(f"ms_skip = {self.ms_skip!r}; valid: 0 <= ms_skip < 1")
        if not isinstance(self.ms_weight, MSWeight):
            raise ValueError(f"ms_weight = {self.ms_weight!r}; valid: an MSWeight")


@dataclass
class LightData:
    """Algorithm 1's output for one light (numpy, float32)."""

    grid: GridSpec
    column: np.ndarray
    s2: np.ndarray
    light_volume: np.ndarray
    pyramid: LightPyramid
    max_width: float
    seconds: float


@dataclass
class RenderResult:
    """Linear float images (height x width, float64) and timings in seconds."""

    emission: np.ndarray
    single: np.ndarray
    multiple: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def total(self) -> np.ndarray:
        return self.emission + self.single + self.multiple


def higher_order_share(ell: float) -> float:
    """``1 - e^-ell``: the probability of at least one event besides the one at the sample, for
    ``ell`` (mean free paths) expected events on the path's two legs."""
    return float(-np.expm1(-ell)) if ell > 0 else 0.0


def light_grid(scene: RenderScene, resolution: int) -> GridSpec:
    """Cubic voxels, ``resolution`` along the longest side, from ``box_min`` (may overhang box_max)."""
    size = np.array(scene.size)
    h = float(size.max() / resolution)
    dims = tuple(int(max(1, math.ceil(s / h - 1e-9))) for s in size)
    return GridSpec(scene.box_min, h, dims)  # type: ignore[arg-type]


class Renderer:
    """Renders one scene; holds the Dr.Jit kernels, the model tables and the per-light data."""

    def __init__(self, scene: RenderScene, settings: RenderSettings | None = None) -> None:
        if not isinstance(scene, RenderScene):
            raise ValueError(f"scene = {scene!r} is not a RenderScene")
        self.scene = scene
        self.settings = settings or RenderSettings()
        self.k = Kernels(scene, self.settings.backend)
        self.grid = light_grid(scene, self.settings.resolution)
        cell = float(np.min(self.k.cell))
        self.step = self.settings.step or 0.5 * min(cell, self.grid.h)
        self.max_step = self.settings.max_step or 0.25 * scene.diagonal
        t = time.perf_counter()
        self.tables: ModelTables = model_tables(scene.medium)
        self.table_seconds = time.perf_counter() - t
        self._lights: dict[int, LightData] = {}

    # ------------------------------------------------------------------ Algorithm 1
    def max_width(self) -> float:
        """The largest blur width (mm) the scene can produce: ``S_max F(ell <= ell_max)``."""
        s_max = 2.0 * self.scene.diagonal
        ell_max = self.scene.medium.scattering * self.scene.max_density * s_max
        ell = np.exp(self.tables.log_ell)
        reach = ell <= max(ell_max, float(ell[0]))
        return float(s_max * self.tables.width_factor[reach].max())

    def prepare_light(self, index: int) -> LightData:
        if index in self._lights:
            return self._lights[index]
        t = time.perf_counter()
        light = self.scene.lights[index]
        self.k.r_min = 0.5 * self.grid.h
        cols = self.k.columns(light, self.grid)
        volume = cols["irradiance"] * np.exp(-self.k.c_ext * cols["column"]) * cols["visibility"]
        width = self.max_width()
        pyramid = build_pyramid(volume, self.grid.h, math.inf if self.settings.all_levels else width)
        data = LightData(
            self.grid, cols["column"], cols["s2"], volume.astype(np.float32), pyramid, width,
            time.perf_counter() - t,
        )  # fmt: skip
        self._lights[index] = data
        return data

    # ------------------------------------------------------------------ helpers
    def _flat(self, array: np.ndarray) -> Any:
        return self.k.m.Float(np.ascontiguousarray(array, dtype=np.float32).ravel())

    def _table1(self, values: np.ndarray, ell: Any) -> Any:
        dr, m = self.k.dr, self.k.m
        log_ell = self.tables.log_ell
        dlog = float(log_ell[1] - log_ell[0])
        u = (dr.log(dr.clip(ell, ELL_MIN, ELL_MAX)) - float(log_ell[0])) / dlog
        u = dr.clip(u, 0.0, len(log_ell) - 1.0)
        i0 = dr.minimum(m.UInt32(u), len(log_ell) - 2)
        f = u - m.Float(i0)
        data = self._flat(values) if not isinstance(values, m.Float) else values
        return dr.lerp(dr.gather(m.Float, data, i0), dr.gather(m.Float, data, i0 + 1), f)

    # ------------------------------------------------------------------ single scattering
    def single(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """(single-scattering image, emission image) for light ``index``."""
        dr, m, k = self.k.dr, self.k.m, self.k
        light = self.scene.lights[index]
        data = self.prepare_light(index)
        s = self.settings
        o, d, rng = k.camera_rays(s.spp, s.seed * 7919 + index)
        t0, t1, t_opaque = k.ray_span(o, d)
        t_sphere, radiance = k.sphere_hit(o, d)
        xi = rng.next_float32()
        column = self._flat(data.column)
        grid = data.grid
        c_ext, c_sca, step = k.c_ext, k.c_sca, float(self.step)
        k.r_min = 1e-3

        def body(t: Any, tau: Any, acc: Any) -> tuple[Any, Any, Any]:
            seg = dr.minimum(step, t1 - t)
            ts = t + xi * seg
            x = o + d * ts
            rho = k.density(x)
            sig_t = c_ext * rho
            dl, dist, irr = k.light_at(light, x)
            col = k.trilinear(column, x, grid.origin, grid.h, grid.dims)
            li = irr * dr.exp(-c_ext * col) * k.visible(x, -dl, dist)
            phase = k.phase_pdf(dr.dot(dl, -d))
            acc = acc + (c_sca * rho * seg) * dr.exp(-(tau + sig_t * xi * seg)) * phase * li
            return t + seg, tau + sig_t * seg, acc

        _, tau, acc = dr.while_loop((m.Float(t0), m.Float(0.0), m.Float(0.0)), lambda t, tau, a: t < t1, body)
        sees_sphere = (t_sphere < 1e29) & (t_sphere <= t_opaque)
        emission = dr.select(sees_sphere, radiance * dr.exp(-tau), 0.0)
        dr.eval(acc, emission)
        return k.reduce_pixels(acc, s.spp), k.reduce_pixels(emission, s.spp)

    # ------------------------------------------------------------------ Algorithm 2
    def multiple(self, index: int) -> np.ndarray:
        """The multiple-scattering image (Algorithm 2) for light ``index``."""
        dr, m, k = self.k.dr, self.k.m, self.k
        light = self.scene.lights[index]
        data = self.prepare_light(index)
        s = self.settings
        if k.c_sca <= 0:
            cam = self.scene.camera
            return np.zeros((cam.height, cam.width))
        o, d, rng = k.camera_rays(s.spp, s.seed * 7919 + index + 104729)
        t0, t1, _ = k.ray_span(o, d)
        xi = rng.next_float32()
        grid = data.grid
        column, s2vol = self._flat(data.column), self._flat(data.s2)
        pyr = data.pyramid
        offsets = np.cumsum([0] + [lv.size for lv in pyr.levels])[:-1]
        pyr_data = self._flat(np.concatenate([lv.ravel() for lv in pyr.levels]))
        n_levels = len(pyr.levels)
        lv_off = m.UInt32(offsets.astype(np.uint32))
        lv_dims = [m.UInt32(np.array([lv.shape[i] for lv in pyr.levels], dtype=np.uint32)) for i in range(3)]
        lv_h = m.Float(np.array(pyr.h, dtype=np.float32))
        w2_host = [float(x) ** 2 for x in pyr.widths]
        lv_w2 = m.Float(np.array(w2_host, dtype=np.float32))
        width_table = self._flat(self.tables.width_factor)
        pms = self._flat(self.tables.ms_phase)
        n_ell, n_theta = self.tables.ms_phase.shape
        log0 = float(self.tables.log_ell[0])
        dlog = float(self.tables.log_ell[1] - self.tables.log_ell[0])
        alpha = self.tables.alpha
        c_ext, c_sca = k.c_ext, k.c_sca
        rule = s.ms_weight
        ratio = (c_ext if rule.camera_leg == "extinction" else k.c_abs) / c_sca
        alpha_c = alpha if rule.curvature else 0.0
        step, max_step, scale = float(self.step), float(self.max_step), float(s.step_scale)
        k.r_min = 0.5 * self.grid.h

        def level_lookup(x: Any, lvl: Any) -> Any:
            dims = tuple(dr.gather(m.UInt32, lv_dims[i], lvl) for i in range(3))
            h = dr.gather(m.Float, lv_h, lvl)
            off = dr.gather(m.UInt32, lv_off, lvl)
            return k.trilinear(pyr_data, x, grid.origin, h, dims, off)

        def pyramid(x: Any, w: Any) -> Any:
            if n_levels == 1:
                return level_lookup(x, m.UInt32(0))
            w2 = w * w
            lo = m.UInt32(0)
            for level_w2 in w2_host[1 : n_levels - 1]:  # lo = the last level whose width is <= w
                lo += dr.select(w2 >= level_w2, 1, 0)
            w2_lo = dr.gather(m.Float, lv_w2, lo)
            w2_hi = dr.gather(m.Float, lv_w2, lo + 1)
            f = dr.clip((w2 - w2_lo) / (w2_hi - w2_lo), 0.0, 1.0)
            return dr.lerp(level_lookup(x, lo), level_lookup(x, lo + 1), f)

        def ms_phase(ell: Any, theta: Any) -> Any:
            u = dr.clip((dr.log(dr.clip(ell, ELL_MIN, ELL_MAX)) - log0) / dlog, 0.0, n_ell - 1.0)
            i0 = dr.minimum(m.UInt32(u), n_ell - 2)
            fu = u - m.Float(i0)
            v = dr.clip(dr.sqrt(dr.clip(theta, 0.0, math.pi) / math.pi) * (n_theta - 1), 0.0, n_theta - 1.0)
            j0 = dr.minimum(m.UInt32(v), n_theta - 2)
            fv = v - m.Float(j0)
            base = i0 * n_theta + j0
            p00 = dr.gather(m.Float, pms, base)
            p01 = dr.gather(m.Float, pms, base + 1)
            p10 = dr.gather(m.Float, pms, base + n_theta)
            p11 = dr.gather(m.Float, pms, base + n_theta + 1)
            return dr.lerp(dr.lerp(p00, p01, fv), dr.lerp(p10, p11, fv), fu)

        def body(t: Any, delta: Any, ell_acc: Any, acc: Any) -> tuple[Any, Any, Any, Any]:
            seg = dr.minimum(delta, t1 - t)
            ts = t + xi * seg
            x = o + d * ts
            b = c_sca * k.density(x)
            ell1 = ell_acc + b * xi * seg
            ell2 = c_sca * k.trilinear(column, x, grid.origin, grid.h, grid.dims)
            s2 = k.trilinear(s2vol, x, grid.origin, grid.h, grid.dims)
            ell = dr.maximum(ell1 + ell2, ELL_MIN)
            w = ((ts - t0) + s2) * self._table1(width_table, ell)
            lum = pyramid(x, w)
            dl, _, _ = k.light_at(light, x)
            theta = dr.acos(dr.clip(dr.dot(dl, -d), -1.0, 1.0))
            optical = ratio * ell1 + (c_ext / c_sca) * ell2 if rule.light_leg else ratio * ell1
            weight = dr.exp(-optical - alpha_c * theta * theta / ell) * ms_phase(ell, theta)
            if rule.exclude_single:
                weight = weight * self._higher_orders(ell)
            acc = acc + b * seg * weight * lum
            sin_phi = dr.maximum(dr.norm(dr.cross(d, dl)), 0.05)
            nxt = dr.clip(scale * 2.0 * w / sin_phi, step, max_step)
            return t + seg, nxt, ell_acc + b * seg, acc

        state = (m.Float(t0), m.Float(step), m.Float(0.0), m.Float(0.0))
        *_, acc = dr.while_loop(state, lambda t, dl, e, a: t < t1, body)
        dr.eval(acc)
        return k.reduce_pixels(acc, s.spp)

    def _higher_orders(self, ell: Any) -> Any:
        """:func:`higher_order_share` on a Dr.Jit array (float32)."""
        dr = self.k.dr
        series = ell * (1.0 - ell * (0.5 - ell / 6.0))  # float32 cancellation for small ell; next: ell^4/24
        return dr.select(ell < 0.05, series, 1.0 - dr.exp(-ell))

    def max_events(self, index: int) -> float:
        """An upper bound on the scattering events (``ell``) that Algorithm 2 sees for light ``index``:
        the largest ``C_sca * column`` to the light over all voxels (the lookups interpolate between
        voxel values, and the blurred light reaches unlit voxels), plus a camera leg through the
        densest voxel along the whole box diagonal (the longest chord of the box)."""
        data = self.prepare_light(index)
        light_leg = float(data.column.max())
        camera_leg = self.scene.max_density * self.scene.diagonal
        return self.scene.medium.scattering * (light_leg + camera_leg)

    def needs_multiple(self, index: int) -> bool:
        """False where light ``index``'s multiple scattering is negligible (``settings.ms_skip``)."""
        s = self.settings
        if not s.multiple or self.scene.medium.scattering <= 0:
            return False
        if s.ms_skip <= 0 or not s.ms_weight.exclude_single:
            return True
        return higher_order_share(self.max_events(index)) >= s.ms_skip

    def _sees_sphere(self, index: int) -> bool:
        return index == 0 and any(getattr(lt, "reference_radius", 0) > 0 for lt in self.scene.lights)

    # ------------------------------------------------------------------ all lights
    def render(self) -> RenderResult:
        """All lights: emission, single and multiple scattering summed over the lights.

        A light whose attenuated light volume is zero at every voxel centre (it reaches no medium,
        e.g. a spot pointing away, or one fully blocked) is skipped for both scattering terms; its
        index is listed in ``info["skipped_lights"]`` (light 0 is never skipped while the scene has a
        reference sphere, which is drawn with light 0's pass). A light whose multiple scattering is
        negligible (:meth:`needs_multiple`) gets single scattering only, listed in
        ``info["multiple_skipped"]``.
        """
        cam = self.scene.camera
        shape = (cam.height, cam.width)
        emission, single, multi = np.zeros(shape), np.zeros(shape), np.zeros(shape)
        timings = {"tables": self.table_seconds, "precompute": 0.0, "single": 0.0, "multiple": 0.0}
        levels, skipped, ms_skipped = [], [], []
        for index in range(len(self.scene.lights)):
            data = self.prepare_light(index)
            timings["precompute"] += data.seconds
            levels.append(len(data.pyramid.levels))
            dark = not np.any(data.light_volume > 0) and not self._sees_sphere(index)
            if dark and self.settings.light_skip:
                skipped.append(index)  # the light reaches no voxel centre of the medium: skip it
                continue
            t = time.perf_counter()
            ss, em = self.single(index)
            single += ss
            if index == 0:  # every reference sphere is drawn once
                emission += em
            timings["single"] += time.perf_counter() - t
            if self.settings.multiple:
                if not self.needs_multiple(index):
                    ms_skipped.append(index)
                    continue
                t = time.perf_counter()
                multi += self.multiple(index)
                timings["multiple"] += time.perf_counter() - t
        info = {
            "pyramid_levels": levels,
            "light_grid": list(self.grid.dims),
            "voxel_mm": self.grid.h,
            "skipped_lights": skipped,
            "multiple_skipped": ms_skipped,
        }
        return RenderResult(emission, single, multi, timings, info)


def render(scene: RenderScene, settings: RenderSettings | None = None) -> RenderResult:
    """Render ``scene``: emission, single and multiple scattering images (linear, float64).

    >>> # see mspsf.render.scenes for ready-made scenes
    """
    return Renderer(scene, settings).render()
