"""A second reference for thin homogeneous media: a path tracer that forces every collision.

Volpath samples free flights, so in the haze (optical depth 0.0022 across) about one camera sample
in 200,000 reaches a second scattering event, and its multiple scattering comes in rare bright
paths: millions of spp would not resolve it. Here every path scatters at every order instead:

- vertex ``k + 1`` lies on the segment of length ``L`` that leaves vertex ``k`` (the camera ray,
  then a direction drawn from the phase function about the previous one), at a distance drawn from
  the exponential truncated to the segment; the path's weight gains the probability of scattering
  there, ``(b / c) (1 - exp(-c L))`` (b scattering, c extinction, 1/mm);
- every vertex takes the light by next-event estimation at a second point of its segment, drawn
  equiangularly about each point or spot light (pdf proportional to ``1 / r^2``: the light's
  ``1 / r^2`` cancels; Kulla and Fajardo 2012), or from the truncated exponential for a directional
  light; the light arrives through the medium (``exp(-c s)`` inside the box) unless an occluder
  blocks it.

Each order is unbiased for the scene the PSF renderer draws: point lights as points (not the
reference spheres volpath needs: they stop no ray here), black occluders, vacuum outside the box.
Radiance per pixel, by scattering order 1 ... ``orders``; mean and standard error over seed batches
(:meth:`OrderImages.summed` gives the orders from one on as a
:class:`mspsf.render.mitsuba_ref.Reference`). Homogeneous media only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from mspsf.mc.sampling import sample_direction
from mspsf.render.kernels import Kernels
from mspsf.render.mitsuba_ref import Reference
from mspsf.render.scene import DirectionalLight, RenderScene

__all__ = ["OrderImages", "forced_collision_orders"]

_MIN_IMPACT = 1e-3
"""Smallest distance (mm) of a segment's line from a light taken in the equiangular pdf."""


@dataclass(frozen=True)
class OrderImages:
    """Radiance by scattering order of ``batches`` seed batches of ``spp`` camera samples per pixel:
    ``batch_images`` is batches x orders x H x W (order 1, the single scattering, first)."""

    batch_images: np.ndarray
    spp: int
    seconds: float

    @property
    def mean(self) -> np.ndarray:
        """Per order, the mean over the batches (orders x H x W)."""
        return self.batch_images.mean(axis=0)

    @property
    def stderr(self) -> np.ndarray:
        """Per order, the standard error of :attr:`mean` over the batches (orders x H x W)."""
        return self.batch_images.std(axis=0, ddof=1) / math.sqrt(len(self.batch_images))

    def summed(self, first: int = 1) -> Reference:
        """The orders ``first`` and up as one :class:`~mspsf.render.mitsuba_ref.Reference` (mean and
        standard error over the batches; max_depth -1): 1 for the whole scattered image, 2 for the
        multiple scattering alone; ValueError outside 1 ... orders."""
        if not 1 <= first <= self.batch_images.shape[1]:
            raise ValueError(f"first = {first!r}; valid: 1 to {self.batch_images.shape[1]} (the orders)")
        return Reference.from_batches(
            self.batch_images[:, first - 1 :].sum(axis=1), self.spp, -1, self.seconds
        )


class _Tracer:
    """One batch's Dr.Jit code over one lane per camera sample."""

    def __init__(self, scene: RenderScene, backend: str | None) -> None:
        self.k = Kernels(scene, backend)
        self.dr, self.m = self.k.dr, self.k.m
        medium = scene.medium
        self.b = medium.scattering
        self.c = medium.absorption + medium.scattering
        self.phase = medium.phase

    def segment_length(self, x: Any, w: Any) -> Any:
        """Distance from ``x`` along ``w`` to the box's far side or the first occluder (mm)."""
        k = self.k
        inv = k._safe_inv(w)
        _, t_far = k.slab(x, inv, k.box_min, k.box_max)
        return self.dr.maximum(k.first_occluder(x, inv, t_far), 0.0)

    def collide(self, rng: Any, length: Any) -> tuple[Any, Any]:
        """(distance drawn from the exponential truncated to [0, length], the probability of scattering
        within the segment, ``(b / c) (1 - exp(-c length))``). Below an optical depth of 1e-3 both use
        their series, which float32's ``1 - exp`` and ``log(1 - x)`` would round away."""
        dr = self.dr
        depth = self.c * length
        small = depth < 1e-3
        reach = dr.select(small, depth * (1.0 - depth * (0.5 - depth / 6.0)), 1.0 - dr.exp(-depth))
        drawn = rng.next_float32() * reach
        s = dr.select(small, drawn * (1.0 + drawn * (0.5 + drawn / 3.0)), -dr.log(1.0 - drawn)) / self.c
        return dr.minimum(s, length), (self.b / self.c) * reach

    def scatter(self, rng: Any, w: Any) -> Any:
        """A direction drawn from the phase function about ``w``: the photon engine's sampler
        (:func:`mspsf.mc.sampling.sample_direction`, exact HG inversion, precise at small angles)."""
        u1, u2 = rng.next_float32(), rng.next_float32()
        return self.m.Array3f(*sample_direction(self.phase, (w[0], w[1], w[2]), u1, u2))

    def light_point(self, rng: Any, light: Any, x: Any, w: Any, length: Any) -> tuple[Any, Any]:
        """(distance s along the segment, ``b exp(-c s) / pdf(s)``) for the next-event point of ``light``:
        equiangular about a point or spot light, the truncated exponential for a directional one."""
        dr = self.dr
        if isinstance(light, DirectionalLight):
            return self.collide(rng, length)
        centre = self.k.vec(light.position)
        along = dr.dot(centre - x, w)
        impact = dr.maximum(dr.norm(x + w * along - centre), _MIN_IMPACT)
        theta_a = dr.atan2(-along, impact)
        theta_b = dr.atan2(length - along, impact)
        s = along + impact * dr.tan(theta_a + rng.next_float32() * (theta_b - theta_a))
        s = dr.clip(s, 0.0, length)
        r2 = impact * impact + (s - along) * (s - along)
        return s, self.b * dr.exp(-self.c * s) * (theta_b - theta_a) * r2 / impact

    def arriving(self, light: Any, y: Any) -> tuple[Any, Any]:
        """(the light's propagation direction at ``y``, its unscattered irradiance there: ``light_at``'s
        times the transmittance of the path's part inside the box, 0 behind an occluder)."""
        dr, k = self.dr, self.k
        d_light, dist, irradiance = k.light_at(light, y)
        to_light = -d_light
        _, t_far = k.slab(y, k._safe_inv(to_light), k.box_min, k.box_max)
        inside = dr.clip(dr.minimum(t_far, dist), 0.0, 1e30)
        return d_light, irradiance * dr.exp(-self.c * inside) * k.visible(y, to_light, dist)

    def next_event(self, rng: Any, x: Any, w: Any, length: Any, towards: Any) -> Any:
        """Radiance leaving the segment ``x + s w`` (0 < s < length) back along ``-w`` after one
        scattering of every light's unscattered light there (per unit path weight)."""
        dr, k = self.dr, self.k
        total = self.m.Float(0.0)
        for light in k.scene.lights:
            s, weight = self.light_point(rng, light, x, w, length)
            d_light, arrives = self.arriving(light, x + w * s)
            total += weight * arrives * k.phase_pdf(dr.dot(d_light, towards))
        return dr.select(length > 0, total, 0.0)

    def camera_segments(self, spp: int, seed: int) -> tuple[Any, Any, Any, Any]:
        """(entry point, direction, length in the medium up to the box's far side or the first occluder,
        RNG) of every camera sample; reference spheres do not stop it (the light is a point here)."""
        dr, k = self.dr, self.k
        o, w, rng = k.camera_rays(spp, seed)
        inv = k._safe_inv(w)
        t_near, t_far = k.slab(o, inv, k.box_min, k.box_max)
        t0 = dr.maximum(t_near, 0.0)
        return o + w * t0, w, dr.maximum(k.first_occluder(o, inv, t_far) - t0, 0.0), rng

    def trace(self, spp: int, seed: int, orders: int) -> list[np.ndarray]:
        """Per order 1 ... ``orders``, the pixel means of one batch (H x W)."""
        dr, k = self.dr, self.k
        x, w, length, rng = self.camera_segments(spp, seed)
        towards = -w
        weight = self.m.Float(1.0)
        images = []
        for _ in range(orders):
            radiance = weight * self.next_event(rng, x, w, length, towards)
            dr.eval(radiance)
            images.append(k.reduce_pixels(radiance, spp))
            s, scatter = self.collide(rng, length)
            weight = weight * dr.select(length > 0, scatter, 0.0)
            x = x + w * s
            w = self.scatter(rng, w)
            towards = -w
            length = self.segment_length(x, w)
            dr.eval(x, w, towards, length, weight, rng)  # the next order's kernel starts from here
        return images


def forced_collision_orders(
    scene: RenderScene, spp: int, batches: int = 4, orders: int = 3, seed: int = 0, backend: str | None = None
) -> OrderImages:
    """Radiance of ``scene`` by scattering order (1 ... ``orders``), ``batches`` independent batches of
    ``spp`` camera samples per pixel (seeds ``seed * 1000 + batch``); ValueError for a heterogeneous
    medium, spp < 1, batches outside 2 ... 999 (the seeds must not overlap) or orders < 2."""
    if scene.density is not None:
        raise ValueError(f"scene {scene.name!r} has a density grid; valid: a homogeneous medium only")
    if spp < 1 or not 2 <= batches < 1000 or orders < 2:
        raise ValueError(
            f"spp = {spp}, batches = {batches}, orders = {orders}; valid: spp >= 1, 2 <= batches <= 999, "
            "orders >= 2"
        )
    tracer = _Tracer(scene, backend)
    start = time.perf_counter()
    stack = np.stack([tracer.trace(spp, seed * 1000 + b, orders) for b in range(batches)])
    return OrderImages(stack, spp, time.perf_counter() - start)
