"""The paper's fast renderer: per-light data (Algorithm 1), the passes per light, the shortcuts, ``render``.

Per light (Algorithm 1, :meth:`Renderer.prepare_light`): on a cubic-voxel grid over the box
(``resolution`` voxels along its longest side, voxel size ``h0``), the column density to the light inside
the box ``int rho ds`` (mm; ``ell_2 = C_sca * column``, the optical depth ``(C_abs + C_sca) * column``),
the medium path length to the light ``s2`` (mm), and the attenuated light volume
``U = E(x) exp(-c column) V(x)`` (``E`` the unshadowed irradiance, ``I / r^2`` with ``r`` clamped below at
``h0 / 2`` for point and spot lights, ``V`` the occluders' visibility). The pyramids
(:mod:`mspsf.render.pyramid`, up to the largest width the scene can produce: ``S_max F(ell_max)`` with
``S_max`` twice the box diagonal and ``ell_max = C_sca max(rho) S_max``) are built for what the reading
needs: ``U`` (eq. 17's source) or ``b U`` (eq. 16's), and for the similarity
transport also the scattered light ``D = E V b T(column)`` or ``b D``
(:func:`mspsf.render.weights.scattered_share`; for the readings with ``diffuse`` the split's forward
part ``E V (e^{-(a + b (1 - f)) col} - e^{-c col})``, ``f = g^m``), and for those readings (the
default) the radiance toward the camera of the rest of the scattered light on its own grid
(``diffuse_resolution``; :mod:`mspsf.render.ordinates`), whose in-scattering is added to the
multiple-scattering image.

The marching kernels are in :mod:`mspsf.render.marching`, the readings of the weight in
:mod:`mspsf.render.weights`. ``emission`` is the reference sphere of a point light with
``reference_radius > 0``, seen directly through the medium.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mspsf.render.kernels import GridSpec, Kernels
from mspsf.render.marching import MarchSteps, march_field, march_multiple, march_single
from mspsf.render.ordinates import (
    MAX_VALUES,
    camera_radiance,
    ordinate_count,
    solve_ordinates,
    split_order,
    split_phase,
)
from mspsf.render.pyramid import LightPyramid, build_pyramid
from mspsf.render.scene import RenderScene, light_directions
from mspsf.render.tables import ModelTables, model_tables
from mspsf.render.weights import MSWeight, scattered_share, transport_coefficient
from mspsf.scene import check_positive

__all__ = [
    "LightData", "MSWeight", "RenderResult", "RenderSettings", "Renderer", "render", "voxel_mean_density",
]  # fmt: skip


@dataclass(frozen=True)
class RenderSettings:
    """How to render. Lengths in mm.

    resolution: light-volume voxels along the box's longest side (>= 2).
    spp: camera samples per pixel (>= 1). seed: integer seed of the jitter.
    stratified: each pixel's samples one per stratum of an ``nx`` x ``ny`` = ``spp`` grid
        (:func:`mspsf.render.kernels.pixel_strata`); False: uniformly random in the pixel (for measuring
        what stratification saves: the room's own noise at 4 spp halves, docs/renderer.md).
    step: single-scattering step and the smallest multiple-scattering step; None: half the smaller
        of the density voxel and the light voxel.
    step_scale: factor on the multiple-scattering step (the projected blur width), > 0.
    max_step: largest multiple-scattering step; None: a quarter of the box diagonal.
    multiple: compute multiple scattering (Algorithm 2). ms_weight: how the contribution is read
        (:class:`~mspsf.render.weights.MSWeight`).
    all_levels: build the pyramid down to one voxel instead of stopping at the scene's largest width
        (for measuring what the cut saves).
    light_skip: skip a light that reaches no medium (see :meth:`Renderer.render`).
    diffuse_resolution: voxels along the box's longest side of the grid the diffuse light is solved on
        (:mod:`mspsf.render.ordinates`; only for readings with ``diffuse``), at most ``resolution``.
    directions: discrete ordinates of the diffuse light (>= 8; only for readings with ``diffuse``); None:
        chosen from the box's scattering optical depth (:func:`mspsf.render.ordinates.ordinate_count`: 64
        in a thin medium, else 128; reported in ``info["directions"]``).
    split_order: the split's order, ``f = g^order`` of every event kept in the forward part (>= 2; 2 is
        delta-Eddington; only for readings with ``diffuse``); None: chosen from the medium's ``g``, the
        directions and the box's scattering optical depth (:func:`mspsf.render.ordinates.split_order`,
        reported in ``info["split_order"]``).
    ms_skip: skip a light's multiple scattering when the reading's share of higher orders at the
        largest number of events a path from that light can collect is below this (0: never skip;
        only for readings that exclude single scattering, which makes the term that small in thin media).
    backend: "llvm" or "cuda" (None: ``$MSPSF_BACKEND`` or llvm).
    """

    resolution: int = 64
    spp: int = 4
    seed: int = 0
    stratified: bool = True
    step: float | None = None
    step_scale: float = 1.0
    max_step: float | None = None
    multiple: bool = True
    ms_weight: MSWeight = field(default_factory=MSWeight)
    all_levels: bool = False
    light_skip: bool = True
    ms_skip: float = 0.01
    diffuse_resolution: int = 32
    directions: int | None = None
    split_order: int | None = None
    backend: str | None = None

    def __post_init__(self) -> None:
        ranges = (("resolution", 2, 1024), ("diffuse_resolution", 2, 1024), ("directions", 8, 1024),
                  ("spp", 1, None), ("seed", 0, None))  # fmt: skip
        for name, lo, _ in ranges:
            value = getattr(self, name)
            if name == "directions" and value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
                raise ValueError(f"{name} = {value!r}; valid: an integer >= {lo}")
        for name, lo, hi in ranges:
            if hi is not None and getattr(self, name) is not None and getattr(self, name) > hi:
                raise ValueError(f"{name} = {getattr(self, name)!r}; valid: an integer from {lo} to {hi}")
        if self.split_order is not None and (
            isinstance(self.split_order, bool) or not isinstance(self.split_order, (int, np.integer))
            or not 2 <= self.split_order <= 64
        ):  # fmt: skip
            raise ValueError(f"split_order = {self.split_order!r}; valid: None or an integer from 2 to 64")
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
    """Algorithm 1's output for one light (numpy, float32): ``pyramids`` holds those of the reading's
    :attr:`~mspsf.render.weights.MSWeight.light_volumes`: ``unscattered`` (of ``U`` or ``b U``),
    ``scattered`` (of ``D`` or ``b D``; the delta's forward part with the reading's ``diffuse``);
    ``diffuse``: the diffuse light's radiance toward the camera (:mod:`mspsf.render.ordinates`), solved at
    the light's first multiple-scattering pass."""

    grid: GridSpec
    column: np.ndarray
    s2: np.ndarray
    light_volume: np.ndarray
    scattered_volume: np.ndarray
    pyramids: dict[str, LightPyramid]
    max_width: float
    seconds: float
    diffuse: np.ndarray | None = None

    @property
    def pyramid(self) -> LightPyramid:
        """The first pyramid (all have the same levels)."""
        return next(iter(self.pyramids.values()))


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


def _overlaps(grid: GridSpec, axis: int, cells: int, lo: float, cell: float) -> np.ndarray:
    """The share of each of ``grid``'s voxels along ``axis`` (rows) that lies in each of ``cells`` cells
    of ``cell`` mm from ``lo`` (columns)."""
    out = grid.origin[axis] + np.arange(grid.dims[axis] + 1) * grid.h
    into = lo + np.arange(cells + 1) * cell
    start = np.maximum(out[:-1, None], into[None, :-1])
    return np.clip(np.minimum(out[1:, None], into[None, 1:]) - start, 0.0, None) / grid.h


def voxel_mean_density(scene: RenderScene, grid: GridSpec) -> np.ndarray:
    """The scene's density averaged over each voxel of ``grid`` (the nearest-voxel density box-filtered,
    zero outside the box): a coarser grid holds the same mass in the same place. A sample at a voxel's
    centre would not: where the density grid is finer along an axis, the coarse centres fall on its
    cell boundaries, and one of every two or four cells stands for all (the plume's 16 x 16 x 32 diffuse
    grid on its 32^3 density: MS bias -10.4 % against -1.9 % with the mean, 64x64; docs/renderer.md)."""
    rho = scene.density_array()
    for axis in range(3):
        cell = scene.size[axis] / rho.shape[axis]
        weights = _overlaps(grid, axis, rho.shape[axis], scene.box_min[axis], cell)
        rho = np.moveaxis(np.tensordot(weights, rho, axes=(1, axis)), 0, axis)
    return rho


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
        self.diffuse_grid = light_grid(scene, min(self.settings.diffuse_resolution, self.settings.resolution))
        events = scene.medium.scattering * scene.max_density * max(scene.size)  # across the box, at most
        self.directions = self.settings.directions or ordinate_count(events)
        weight, values = self.settings.ms_weight, math.prod(self.diffuse_grid.dims) * self.directions
        if weight.diffuse and values > MAX_VALUES:
            raise ValueError(
                f"diffuse_resolution = {self.settings.diffuse_resolution}, directions = "
                f"{self.directions}: {values} radiance values on {self.diffuse_grid.dims} voxels; "
                f"valid for the diffuse light: voxels x directions <= {MAX_VALUES} (e.g. 64^3 with 128 "
                "directions)"
            )
        cell = float(np.min(self.k.cell))
        self.step = self.settings.step or 0.5 * min(cell, self.grid.h)
        self.max_step = self.settings.max_step or 0.25 * scene.diagonal
        t = time.perf_counter()
        g = scene.medium.phase.mean_cosine
        self.split_order = self.settings.split_order or split_order(g, self.directions, events)
        self.tables: ModelTables = model_tables(
            scene.medium, self.settings.ms_weight.corner, self.settings.ms_weight.angular
        )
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
        """Columns, ``s2``, the unscattered light ``U``, the scattered light ``D`` and the pyramids the
        reading needs, for light ``index``."""
        if index in self._lights:
            return self._lights[index]
        t = time.perf_counter()
        light = self.scene.lights[index]
        med = self.scene.medium
        weight = self.settings.ms_weight
        self.k.r_min = 0.5 * self.grid.h
        cols = self.k.columns(light, self.grid)
        unshadowed = cols["irradiance"].astype(np.float64) * cols["visibility"]
        volumes = {"unscattered": unshadowed * np.exp(-self.k.c_ext * cols["column"])}
        kept = weight.forward_fraction(med.phase.mean_cosine, self.split_order)
        share = scattered_share(cols["column"], med.absorption, med.scattering, kept)
        volumes["scattered"] = (kept if weight.diffuse else 1.0) * unshadowed * share
        width = self.max_width()
        top = math.inf if self.settings.all_levels else width
        names = weight.light_volumes
        source = med.scattering * cols["density"] if weight.source == "eq16" else 1.0
        pyramids = {name: build_pyramid(volumes[name] * source, self.grid.h, top) for name in names}
        data = LightData(
            self.grid, cols["column"], cols["s2"], volumes["unscattered"].astype(np.float32),
            volumes["scattered"].astype(np.float32), pyramids, width, time.perf_counter() - t,
        )  # fmt: skip
        self._lights[index] = data
        return data

    def _diffuse(self, light: Any) -> np.ndarray:
        """The diffuse light of ``light`` on :attr:`diffuse_grid` (voxel centres inside occluders hold
        none): the radiance toward the camera per unit scattering coefficient
        (:mod:`mspsf.render.ordinates`) of the split's diffuse light, whose source is
        ``b (1 - f) R`` with the reduced beam ``R = E V e^{-(a + b (1 - f)) col}``; the density is each
        voxel's mean (:func:`voxel_mean_density`), the column the one to its centre."""
        grid = self.diffuse_grid
        self.k.r_min = 0.5 * grid.h
        cols = self.k.columns(light, grid)
        self.k.r_min = 0.5 * self.grid.h
        unshadowed = cols["irradiance"] * cols["visibility"]
        rho = voxel_mean_density(self.scene, grid)
        return self._ordinates(light, grid, rho, unshadowed, cols["column"], self._free_voxels(grid))

    def _ordinates(
        self, light: Any, grid: GridSpec, rho: np.ndarray, unshadowed: np.ndarray, column: np.ndarray,
        free: np.ndarray,
    ) -> np.ndarray:  # fmt: skip
        """The discrete-ordinates solve of :meth:`_diffuse`."""
        med = self.scene.medium
        f, g_rest = split_phase(med.phase.mean_cosine, self.split_order)
        reduced_unit = transport_coefficient(med.absorption, med.scattering, f)  # a + b (1 - f)
        scattering = med.scattering * (1.0 - f) * rho
        source = scattering * unshadowed * np.exp(-reduced_unit * column)
        centres = grid.centres()
        field = solve_ordinates(
            source, light_directions(light, centres), scattering, reduced_unit * rho, g_rest, grid.h,
            self.directions, free,
        )  # fmt: skip
        toward = np.asarray(self.scene.camera.origin, np.float64)[:, None, None, None] - centres
        toward /= np.maximum(np.linalg.norm(toward, axis=0), 1e-12)  # the camera at a voxel centre: any
        return camera_radiance(field, toward, f, g_rest)

    def _free_voxels(self, g: GridSpec) -> np.ndarray:
        """True at ``g``'s voxel centres that are not inside an occluder."""
        x, y, z = g.centres()
        free = np.ones(g.dims, bool)
        for occ in self.scene.occluders:
            lo, hi = occ.min, occ.max
            free &= ~((x > lo[0]) & (x < hi[0]) & (y > lo[1]) & (y < hi[1]) & (z > lo[2]) & (z < hi[2]))
        return free

    # ------------------------------------------------------------------ the passes
    def _steps(self, seed: int) -> MarchSteps:
        s = self.settings
        return MarchSteps(
            float(self.step), float(self.max_step), float(s.step_scale), s.spp, seed, s.stratified
        )

    def single(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """(single-scattering image, emission image) for light ``index``."""
        data = self.prepare_light(index)
        steps = self._steps(self.settings.seed * 7919 + index)
        return march_single(self.k, self.scene.lights[index], data.grid, data.column, steps)

    def multiple(self, index: int) -> np.ndarray:
        """The multiple-scattering image (Algorithm 2) for light ``index``."""
        if self.k.c_sca <= 0:
            cam = self.scene.camera
            return np.zeros((cam.height, cam.width))
        data = self.prepare_light(index)
        steps = self._steps(self.settings.seed * 7919 + index + 104729)
        volumes = {"column": data.column, "s2": data.s2}
        image = march_multiple(
            self.k, self.scene.lights[index], data.grid, volumes, data.pyramids, self.tables,
            self.settings.ms_weight, steps, 0.5 * self.grid.h,
        )  # fmt: skip
        if not self.settings.ms_weight.diffuse:
            return image
        if data.diffuse is None:  # solved at first use: not for lights whose multiple scattering is skipped
            data.diffuse = self._diffuse(self.scene.lights[index])
        fixed = dataclasses.replace(steps, max_step=float(self.step), step_scale=1.0, seed=steps.seed + 1)
        return image + march_field(self.k, self.diffuse_grid, data.diffuse, fixed)

    def max_events(self, index: int) -> float:
        """An upper bound on the scattering events (``ell``) that Algorithm 2 sees for light ``index``:
        the largest ``C_sca * column`` to the light over all voxels (the lookups interpolate between
        voxel values, and the blurred light reaches unlit voxels), plus a camera leg through the
        densest voxel along the whole box diagonal (the longest chord of the box)."""
        data = self.prepare_light(index)
        light_leg = float(data.column.max())
        camera_leg = self.scene.max_density * self.scene.diagonal
        return self.scene.medium.scattering * (light_leg + camera_leg)

    def higher_order_bound(self, index: int) -> float:
        """An upper bound on the reading's factor for paths of more than one event, light ``index``:
        ``ell`` at :meth:`max_events` for the similarity transport (``b T <= b col``); 1 for line 13 as
        printed, which keeps single scattering."""
        if self.settings.ms_weight.transport == "extinction":
            return 1.0
        return self.max_events(index)

    def needs_multiple(self, index: int) -> bool:
        """False where light ``index``'s multiple scattering is negligible (``settings.ms_skip``)."""
        s = self.settings
        if not s.multiple or self.scene.medium.scattering <= 0:
            return False
        return s.ms_skip <= 0 or self.higher_order_bound(index) >= s.ms_skip

    def _sees_sphere(self, index: int) -> bool:
        return index == 0 and any(getattr(lt, "reference_radius", 0) > 0 for lt in self.scene.lights)

    # ------------------------------------------------------------------ all lights
    def render(self, on_phase: Callable[[str], None] | None = None) -> RenderResult:
        """All lights: emission, single and multiple scattering summed over the lights; ``on_phase``
        (if given) is called with a short text as each light's phase starts (for progress display).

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
        lights = len(self.scene.lights)
        phase = on_phase or (lambda text: None)
        for index in range(lights):
            phase(f"light {index + 1} of {lights}: light volume")
            data = self.prepare_light(index)
            timings["precompute"] += data.seconds
            levels.append(len(data.pyramid.levels))
            dark = not np.any(data.light_volume > 0) and not self._sees_sphere(index)
            if dark and self.settings.light_skip:
                skipped.append(index)  # the light reaches no voxel centre of the medium: skip it
                continue
            phase(f"light {index + 1} of {lights}: single scattering")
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
                phase(f"light {index + 1} of {lights}: multiple scattering")
                t = time.perf_counter()
                multi += self.multiple(index)
                timings["multiple"] += time.perf_counter() - t
        info = {
            "pyramid_levels": levels,
            "light_grid": list(self.grid.dims),
            "voxel_mm": self.grid.h,
            "skipped_lights": skipped,
            "multiple_skipped": ms_skipped,
            "split_order": self.split_order if self.settings.ms_weight.diffuse else None,
            "directions": self.directions if self.settings.ms_weight.diffuse else None,
            "diffuse_grid": list(self.diffuse_grid.dims) if self.settings.ms_weight.diffuse else None,
        }
        return RenderResult(emission, single, multi, timings, info)


def render(
    scene: RenderScene, settings: RenderSettings | None = None, on_phase: Callable[[str], None] | None = None
) -> RenderResult:
    """Render ``scene``: emission, single and multiple scattering images (linear, float64);
    ``on_phase`` as in :meth:`Renderer.render`.

    >>> # see mspsf.render.scenes for ready-made scenes
    """
    return Renderer(scene, settings).render(on_phase)
