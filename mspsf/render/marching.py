"""The camera-ray marchers: single scattering, the diffuse light and Algorithm 2 (multiple
scattering), as Dr.Jit loops. All three march the same camera rays with one jittered sample per step
(the same jitter offset for all steps of a ray, a fresh one per ray).

Single scattering (:func:`march_single`) and the diffuse light (:func:`march_field`) share one
fixed-step loop (``_march_fixed``): steps ``step`` (mm), camera transmittance accumulated exactly for
piecewise-constant density along the steps, and a per-sample radiance toward the camera that each
marcher supplies. Single scattering scores the light's irradiance at the sample, its transmittance
``exp(-c column)`` looked up trilinearly in the column volume, occluder shadows tested exactly, times
the phase function; the diffuse light scores the discrete-ordinates solver's radiance toward the camera
(:mod:`mspsf.render.ordinates`), looked up trilinearly.

Multiple scattering (:func:`march_multiple`, Algorithm 2), per sample ``x_i`` of the camera ray:
``s1`` = path length in the box from the camera (or box entry) to ``x_i``, ``s2`` from the volume
(the in-box length to the light: lines 1-2 print distances to the camera and the light, which would
count empty space outside the box as blurring path), ``ell_1 += b(x_i) step``, ``ell_2`` from the
volume, ``ell = ell_1 + ell_2``; the width ``w = (s1 + s2) F(ell)`` from eq. 18 (the model's table;
with the reading's ``blur_path = "light_leg"``, ``w = s2 F(ell_2)`` and the turn's ``ell = ell_2``);
the pyramids looked up at ``x_i`` trilinearly in the two levels whose widths bracket ``w``, blended
with the weight that gives the blend the variance ``w^2`` (levels mix as Gaussians: the mixture's
variance is the weighted sum); widths beyond the top level use the top level. ``theta`` = angle
between the light's propagation direction at ``x_i`` and the direction to the camera;
``P = P_MS(ell, theta)`` from the model's table; the contribution as read by
:class:`~mspsf.render.weights.MSWeight`. The next step is the projection of the sphere of radius ``w``
along the light direction onto the ray, ``step_scale * 2 w / sin(phi)`` (``phi`` the angle between ray
and light direction, ``sin`` floored at 0.05), kept between ``step`` and ``max_step``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mspsf.render.kernels import GridSpec, Kernels
from mspsf.render.pyramid import LightPyramid
from mspsf.render.tables import ELL_MAX, ELL_MIN
from mspsf.render.weights import MSWeight, transport_coefficient

__all__ = ["MarchSteps", "march_field", "march_multiple", "march_single", "share_after_first_event"]


@dataclass(frozen=True)
class MarchSteps:
    """Step lengths (mm) and the camera sampling of one pass (``stratified``: the samples of a pixel on
    its strata, :meth:`~mspsf.render.kernels.Kernels.pixel_samples`)."""

    step: float
    max_step: float
    step_scale: float
    spp: int
    seed: int
    stratified: bool = True


def _flat(k: Kernels, array: np.ndarray) -> Any:
    return k.m.Float(np.ascontiguousarray(array, dtype=np.float32).ravel())


def share_after_first_event(k: Kernels, col: Any, kappa: float) -> Any:
    """``b T(col)`` (:func:`mspsf.render.weights.scattered_share`) on a Dr.Jit array (float32)."""
    dr = k.dr
    y = (k.c_ext - kappa) * col
    small = dr.abs(y) < 1e-3
    ratio = dr.select(small, 1.0 - y * (0.5 - y / 6.0), (1.0 - dr.exp(-y)) / dr.select(small, 1.0, y))
    return k.c_sca * col * dr.exp(-kappa * col) * ratio


@dataclass(frozen=True)
class _CameraRays:
    """One pass's camera rays (Dr.Jit arrays, one lane per ray): origins ``o``, unit directions ``d``,
    the span ``t0 .. t1`` (mm) marched in the medium box, the first opaque hit ``t_opaque`` (mm, 1e30 if
    none; see :meth:`~mspsf.render.kernels.Kernels.ray_span`) and the ray's jitter ``xi`` in [0, 1)."""

    o: Any
    d: Any
    t0: Any
    t1: Any
    t_opaque: Any
    xi: Any

    def sample(self, dr: Any, t: Any, step: Any) -> tuple[Any, Any, Any]:
        """(segment length, its sample's ``t``, the sample point) of the step of length ``step`` (mm) from
        ``t``, cut at ``t1``: the sample lies at the ray's jitter ``xi`` into the segment."""
        seg = dr.minimum(step, self.t1 - t)
        ts = t + self.xi * seg
        return seg, ts, self.o + self.d * ts


def _camera_rays(k: Kernels, steps: MarchSteps) -> _CameraRays:
    """``steps.spp`` camera rays per pixel, their span in the box and one jitter per ray."""
    o, d, rng = k.camera_rays(steps.spp, steps.seed, steps.stratified)
    t0, t1, t_opaque = k.ray_span(o, d)
    return _CameraRays(o, d, t0, t1, t_opaque, rng.next_float32())


def _march_fixed(k: Kernels, rays: _CameraRays, step: float, radiance_at: Callable[[Any, Any], Any]) -> tuple:
    """(optical depth to ``t1``, in-scattered radiance) along ``rays`` at fixed steps ``step`` (mm).

    Per step, one sample ``x`` (:meth:`_CameraRays.sample`) scores ``b(x) seg T(x) radiance_at(x, d)``:
    ``T`` the camera transmittance, exact for density constant along each step; ``radiance_at(x, d)``
    the radiance a unit scattering coefficient at ``x`` sends toward the camera (along ``-d``), traced
    once into the Dr.Jit loop.
    """
    dr, m = k.dr, k.m
    c_ext, c_sca = k.c_ext, k.c_sca

    def body(t: Any, tau: Any, acc: Any) -> tuple[Any, Any, Any]:
        seg, _, x = rays.sample(dr, t, step)
        rho = k.density(x)
        sig_t = c_ext * rho
        transmittance = dr.exp(-(tau + sig_t * rays.xi * seg))
        acc = acc + (c_sca * rho * seg) * transmittance * radiance_at(x, rays.d)
        return t + seg, tau + sig_t * seg, acc

    state = (m.Float(rays.t0), m.Float(0.0), m.Float(0.0))
    _, tau, acc = dr.while_loop(state, lambda t, tau, a: t < rays.t1, body)
    return tau, acc


def march_single(k: Kernels, light: Any, grid: GridSpec, column: np.ndarray, steps: MarchSteps) -> tuple:
    """(single-scattering image, emission image) of one light; ``column`` the light's column volume."""
    dr = k.dr
    rays = _camera_rays(k, steps)
    col_data = _flat(k, column)
    c_ext = k.c_ext
    k.r_min = 1e-3

    def in_scattered(x: Any, d: Any) -> Any:
        dl, dist, irr = k.light_at(light, x)
        col = k.trilinear(col_data, x, grid.origin, grid.h, grid.dims)
        li = irr * dr.exp(-c_ext * col) * k.visible(x, -dl, dist)
        return k.phase_pdf(dr.dot(dl, -d)) * li

    tau, acc = _march_fixed(k, rays, float(steps.step), in_scattered)
    t_sphere, radiance = k.sphere_hit(rays.o, rays.d)
    sees_sphere = (t_sphere < 1e29) & (t_sphere <= rays.t_opaque)
    emission = dr.select(sees_sphere, radiance * dr.exp(-tau), 0.0)
    dr.eval(acc, emission)
    return k.reduce_pixels(acc, steps.spp), k.reduce_pixels(emission, steps.spp)


def march_field(k: Kernels, grid: GridSpec, radiance: np.ndarray, steps: MarchSteps) -> np.ndarray:
    """The camera's in-scattering of ``radiance`` (on ``grid``, looked up trilinearly): the radiance that a
    unit scattering coefficient at ``x`` sends toward the camera (:mod:`mspsf.render.ordinates`), at fixed
    jittered steps like :func:`march_single`, times the exact camera transmittance."""
    data = _flat(k, radiance)
    _, acc = _march_fixed(
        k, _camera_rays(k, steps), float(steps.step),
        lambda x, d: k.trilinear(data, x, grid.origin, grid.h, grid.dims),
    )  # fmt: skip
    k.dr.eval(acc)
    return k.reduce_pixels(acc, steps.spp)


def march_multiple(
    k: Kernels,
    light: Any,
    grid: GridSpec,
    volumes: dict[str, np.ndarray],
    pyramids: dict[str, LightPyramid],
    tables: Any,
    weight: MSWeight,
    steps: MarchSteps,
    r_min: float,
) -> np.ndarray:
    """Algorithm 2's image for one light.

    ``volumes``: ``column`` and ``s2`` (mm) on ``grid``; ``pyramids``: those the reading uses, all with
    the same levels: ``unscattered`` (of ``U`` or ``b U``), ``scattered`` (of ``D`` or ``b D``);
    ``tables``: a :class:`~mspsf.render.tables.ModelTables` filled for this reading's angular table.
    """
    dr, m = k.dr, k.m
    rays = _camera_rays(k, steps)
    column, s2vol = _flat(k, volumes["column"]), _flat(k, volumes["s2"])
    pyr = next(iter(pyramids.values()))  # the levels' geometry (all pyramids share it)
    offsets = np.cumsum([0] + [lv.size for lv in pyr.levels])[:-1]
    pyr_data = {
        name: _flat(k, np.concatenate([lv.ravel() for lv in p.levels])) for name, p in pyramids.items()
    }
    n_levels = len(pyr.levels)
    lv_off = m.UInt32(offsets.astype(np.uint32))
    lv_dims = [m.UInt32(np.array([lv.shape[i] for lv in pyr.levels], dtype=np.uint32)) for i in range(3)]
    lv_h = m.Float(np.array(pyr.h, dtype=np.float32))
    w2_host = [float(x) ** 2 for x in pyr.widths]
    lv_w2 = m.Float(np.array(w2_host, dtype=np.float32))
    width_table = _flat(k, tables.width_factor)
    pms = _flat(k, tables.ms_phase)
    n_ell, n_theta = tables.ms_phase.shape
    log0 = float(tables.log_ell[0])
    dlog = float(tables.log_ell[1] - tables.log_ell[0])
    c_ext, c_sca, c_abs = k.c_ext, k.c_sca, k.c_abs
    g = k.scene.medium.phase.mean_cosine
    kappa = transport_coefficient(c_abs, c_sca, g)
    alpha_c = tables.alpha if weight.curvature else 0.0
    light_leg_only = weight.blur_path == "light_leg"
    step, max_step, scale = float(steps.step), float(steps.max_step), float(steps.step_scale)
    k.r_min = r_min

    def table1(values: Any, ell: Any) -> Any:
        u = (dr.log(dr.clip(ell, ELL_MIN, ELL_MAX)) - log0) / dlog
        u = dr.clip(u, 0.0, n_ell - 1.0)
        i0 = dr.minimum(m.UInt32(u), n_ell - 2)
        f = u - m.Float(i0)
        return dr.lerp(dr.gather(m.Float, values, i0), dr.gather(m.Float, values, i0 + 1), f)

    def level_lookup(data: Any, x: Any, lvl: Any) -> Any:
        dims = tuple(dr.gather(m.UInt32, lv_dims[i], lvl) for i in range(3))
        h = dr.gather(m.Float, lv_h, lvl)
        off = dr.gather(m.UInt32, lv_off, lvl)
        return k.trilinear(data, x, grid.origin, h, dims, off)

    def pyramid(data: Any, x: Any, w: Any) -> Any:
        if n_levels == 1:
            return level_lookup(data, x, m.UInt32(0))
        w2 = w * w
        lo = m.UInt32(0)
        for level_w2 in w2_host[1 : n_levels - 1]:  # lo = the last level whose width is <= w
            lo += dr.select(w2 >= level_w2, 1, 0)
        w2_lo = dr.gather(m.Float, lv_w2, lo)
        w2_hi = dr.gather(m.Float, lv_w2, lo + 1)
        f = dr.clip((w2 - w2_lo) / (w2_hi - w2_lo), 0.0, 1.0)
        return dr.lerp(level_lookup(data, x, lo), level_lookup(data, x, lo + 1), f)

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

    def light_term(x: Any, w: Any, ell: Any, ell1: Any) -> Any:
        """The light the sample scores, times the reading's attenuation."""
        if weight.transport == "similarity":
            col1 = ell1 / c_sca
            if weight.camera_leg == "extinction":
                return pyramid(pyr_data["scattered"], x, w) * dr.exp(-c_ext * col1)
            scattered = pyramid(pyr_data["scattered"], x, w) * dr.exp(-kappa * col1)
            return scattered + pyramid(pyr_data["unscattered"], x, w) * share_after_first_event(
                k, col1, kappa
            )
        return pyramid(pyr_data["unscattered"], x, w) * dr.exp(-(c_ext / c_sca) * ell)  # line 13 as printed

    def body(t: Any, delta: Any, ell_acc: Any, acc: Any) -> tuple[Any, Any, Any, Any]:
        seg, ts, x = rays.sample(dr, t, delta)
        b = c_sca * k.density(x)
        ell1 = ell_acc + b * rays.xi * seg
        ell2 = c_sca * k.trilinear(column, x, grid.origin, grid.h, grid.dims)
        s2 = k.trilinear(s2vol, x, grid.origin, grid.h, grid.dims)
        if light_leg_only:  # the camera leg is the ray itself: neither blurs nor turns
            ell = dr.maximum(ell2, ELL_MIN)
            w = s2 * table1(width_table, ell)
        else:
            ell = dr.maximum(ell1 + ell2, ELL_MIN)
            w = ((ts - rays.t0) + s2) * table1(width_table, ell)
        dl, _, _ = k.light_at(light, x)
        theta = dr.acos(dr.clip(dr.dot(dl, -rays.d), -1.0, 1.0))
        angular = dr.exp(-alpha_c * theta * theta / ell) * ms_phase(ell, theta)
        measure = b * seg if weight.source == "eq17" else seg
        acc = acc + measure * angular * light_term(x, w, ell, ell1)
        sin_phi = dr.maximum(dr.norm(dr.cross(rays.d, dl)), 0.05)
        nxt = dr.clip(scale * 2.0 * w / sin_phi, step, max_step)
        return t + seg, nxt, ell_acc + b * seg, acc

    state = (m.Float(rays.t0), m.Float(step), m.Float(0.0), m.Float(0.0))
    *_, acc = dr.while_loop(state, lambda t, dl, e, a: t < rays.t1, body)
    dr.eval(acc)
    return k.reduce_pixels(acc, steps.spp)
