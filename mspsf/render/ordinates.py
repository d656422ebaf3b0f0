"""The diffuse light by discrete ordinates after a split of the phase function (numpy).

The HG phase function is split as ``p_g = f delta + (1 - f) HG_{g'}`` with ``f = g^m`` and
``g' = (g - f) / (1 - f)`` (the sum keeps the mean cosine ``g``; order ``m = 2`` is the delta-Eddington
split, ``g' = g / (1 + g)``: Joseph, Wiscombe and Weinman, J. Atmos. Sci. 33 (1976) 2452; the renderer
takes the highest order whose rest its directions carry, :func:`split_order`, except in a thin medium,
where it takes delta-Eddington at fewer directions, :func:`ordinate_count`). Light scattered into
the delta goes on as if unscattered, so the *reduced beam* ``R = E V e^{-c* col}`` with
``c* = a + b (1 - f)`` (per unit density) holds the unscattered light ``U`` and the forward part
``F = R - U``, which the renderer carries along the light's direction (:mod:`mspsf.render.weights`,
``diffuse``). What is left, the diffuse radiance ``L(x, w)``, solves

    w . grad L = -c* L + b (1 - f) int HG_{g'}(w . w') L(w') dw' + b (1 - f) HG_{g'}(w . w_L) R

(``w_L`` the light's direction of travel at ``x``) with no light coming in from outside the grid or out
of occluders. Its phase function is broader than HG's (``g'`` = 0.44 for ``g`` = 0.8 at order 2, 0.76
at order 8), so a hundred-odd directions carry it. With ``f = g`` and ``g' = 0`` this is the split of
the retired diffusion solver (docs/renderer.md), whose isotropic source put the once-scattered light in
every direction at once; here it leaves the beam as the HG lobe it is.

Discretisation: ``n`` directions on a Fibonacci sphere with equal weights ``4 pi / n``
(:func:`directions`); per direction a semi-Lagrangian upwind sweep on the voxel centres, plane by plane
along the direction's dominant axis (:class:`Sweeps`: bilinear interpolation in the previous plane, the
source averaged over the step, the attenuation exact for the step's mean extinction); source iteration,
one scattering generation per iteration, until a generation's scattered power is below
:data:`TOLERANCE` of the sum; the rest summed as the geometric series of the last two generations'
ratio. The discrete phase matrix is normalised by rows and columns, so scattering keeps energy and an
isotropic radiance stays isotropic.

The camera (:func:`camera_radiance`): a pinhole sees voxel ``x`` along one direction ``w_c(x)``, so the
radiance that a unit scattering coefficient at ``x`` sends to it is a field on the grid, scored with the
same split phase: ``(1 - f) sum_k w_k HG_{g'}(w_k . w_c) L_k + f L(w_c)``, ``L(w_c)`` interpolated between
the directions with a von Mises-Fisher kernel of concentration ``n / pi`` (a spread of half the
directions' spacing ``sqrt(4 pi / n)``; the spot's whole-image error at 64x64 is within 0.02 of its
least for concentrations from 0.6 to 2 times that, measured at 64 and 128 directions). Lengths in mm,
coefficients in 1/mm, radiance in the light's irradiance units per steradian.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from mspsf.scene import HenyeyGreenstein, check_positive

__all__ = [
    "MAX_GENERATIONS",
    "MAX_ORDER",
    "MAX_VALUES",
    "REST_MAX",
    "THIN_EVENTS",
    "TOLERANCE",
    "OrdinatesField",
    "Sweeps",
    "camera_radiance",
    "directions",
    "ordinate_count",
    "phase_matrix",
    "solve_ordinates",
    "split_order",
    "split_phase",
]  # fmt: skip

TOLERANCE = 1e-3
"""A generation's scattered power, relative to the sum so far, below which the iteration stops."""
MAX_GENERATIONS = 400
SINKHORN = 30
"""Alternating row and column normalisations of the discrete phase matrix."""
MAX_VALUES = 2**25
"""The most radiance values (voxels x directions) a solve may hold: it keeps about ten arrays of that
many float64 values (2^25: 64^3 voxels and 128 directions, some 3 GB)."""


REST_MAX = {64: 0.70, 128: 0.76}
"""The largest mean cosine of the split's rest that :func:`split_order` allows (dimensionless), by the
number of directions (the entry at or below it; fewer than 64 take 64's), read off the measured orders
(docs/renderer.md). At 128 directions (16x16) the cubes' biases fall with the order down to a rest of
0.76 (g 0.8: +7.9 % at order 2, +0.1 % at 8; g 0.85: +7.4 % at 2, +1.2 % at 6 (rest 0.76), -1.8 % at 8)
and the thin box's point light is within 1.4 % of volpath from order 4 up. At 64 directions the rest
must be broader: the cloud (g 0.85, 64x64) is +0.8 % at order 2, -1.1 % at 4 (rest 0.69), -5.1 % at 6
(-1.9 % at 128 directions), the thin box +2.8 % at 4 (rest 0.71) and +7.2 % at 6."""
MAX_ORDER = 8
"""The highest order :func:`split_order` chooses (``f = g^8``: 2 % at g = 0.6, 17 % at g = 0.8)."""


def split_phase(g: float, order: int = 2) -> tuple[float, float]:
    """``(f, g')``: the delta's share ``f = g^order`` and the mean cosine ``(g - f) / (1 - f)`` of the HG
    rest (the sum keeps the mean cosine ``g``); order 2 is delta-Eddington (``g' = g / (1 + g)``)."""
    if int(order) != order or order < 2:
        raise ValueError(f"split order = {order!r}; valid: an integer >= 2")
    f = g**order
    return f, (g - f) / (1.0 - f) if f < 1.0 else 0.0


THIN_EVENTS = 1.0
"""The scattering optical depth across the box (its longest side at the peak density: the events a
path crossing it expects) below which the medium is thin (dimensionless): there :func:`split_order`
takes delta-Eddington and :func:`ordinate_count` 64 directions. Few events happen, so the split's own
error, which the higher orders remove, has little to build on (it grows with the events: the cubes of
optical depth 2.25 and 5, +8 % at order 2), while the narrow rest of a higher order, emitted around a
compact source, brings back ray effects (the room at 256x256, optical depth 0.5 with a point light
inside, g 0.9: MS bias -6.8 % and whole RMSE 0.071 at order 5 with 128 directions, -2.3 % and 0.052 at
order 2 with 64; docs/renderer.md, "The thin rule"). The room and the thin box cross 0.5, the haze
0.002; the spot, the enclosure and the cube of optical depth 2.25, the next thinnest, 2.0-2.2."""


def ordinate_count(events: float) -> int:
    """The directions the renderer solves the diffuse light with when none are set: 64 where the medium
    is thin (``events``, the box's scattering optical depth, below :data:`THIN_EVENTS`), else 128."""
    return 64 if events < THIN_EVENTS else 128


def split_order(g: float, directions: int = 128, events: float = math.inf) -> int:
    """The split's order: 2 (delta-Eddington) where the medium is thin (``events``, the box's scattering
    optical depth, below :data:`THIN_EVENTS`); else the highest order from 2 to :data:`MAX_ORDER` whose
    rest's mean cosine is at most :data:`REST_MAX` for ``directions`` (order 2's, ``g / (1 + g)``, is at
    most 0.5): the less of the HG lobe the delta takes, the smaller the split's own error (its multiple
    scattering in a cube of optical depth 2.25, g 0.8, by volpath: +10.7 % at order 2, +1.0 % at 6:
    studies/render_truncation.py), as long as the directions carry what is left."""
    if events < THIN_EVENTS:
        return 2
    cap = REST_MAX[max([n for n in REST_MAX if n <= directions], default=min(REST_MAX))]
    return max(m for m in range(2, MAX_ORDER + 1) if split_phase(g, m)[1] <= cap)


def directions(n: int) -> np.ndarray:
    """``n`` unit directions (n x 3) on a Fibonacci sphere; each stands for the solid angle ``4 pi / n``."""
    if int(n) != n or n < 8:
        raise ValueError(f"directions = {n!r}; valid: an integer >= 8")
    i = np.arange(int(n)) + 0.5
    z = 1.0 - 2.0 * i / n
    azimuth = np.pi * (1.0 + np.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(azimuth), r * np.sin(azimuth), z], axis=1)


def _upwind(p: np.ndarray, weights: tuple[np.ndarray, ...]) -> np.ndarray:
    """``p`` (m x ... x nu x nv) read at ``(u - du, v - dv)`` per direction, bilinearly (``0 <= du, dv
    <= 1``; ``weights`` the four corners' ``(1 - du)(1 - dv)``, ``du (1 - dv)``, ``(1 - du) dv``,
    ``du dv``, each m x 1 ...); zero where that is outside the last two axes."""
    w00, w10, w01, w11 = weights
    out = w00 * p
    out[..., 1:, :] += w10 * p[..., :-1, :]
    out[..., :, 1:] += w01 * p[..., :, :-1]
    out[..., 1:, 1:] += w11 * p[..., :-1, :-1]
    return out


def _oriented(array: np.ndarray, flips: list[tuple[bool, bool, bool]]) -> np.ndarray:
    """Per direction ``k``, ``array[k]`` (3-D) flipped along the axes where ``flips[k]`` is True."""
    return np.stack(
        [
            a[tuple(slice(None, None, -1) if f else slice(None) for f in flip)]
            for a, flip in zip(array, flips, strict=True)
        ]
    )


class Sweeps:
    """The transport sweeps along ``dirs`` (n x 3, unit) through a medium of ``extinction`` (grid, 1/mm)
    on cubic voxels of ``h`` mm, with nothing coming in from outside the grid; the geometry and the
    attenuation are prepared once, for every source that is then swept (:meth:`__call__`).

    Per step of ``h / |w_a|`` along the dominant axis ``a``: ``L = L_up e^{-c s} + S (1 - e^{-c s}) / c``
    with ``L_up``, and the step's mean ``S`` and ``c``, read bilinearly in the previous plane (the first
    plane's step is half, from the grid's face). ``medium`` marks the voxels outside occluders (default
    all): inside them the radiance is zero, and an occluder's face is like the grid's (nothing comes out
    of it; its voxels count as extinction 0 in the step's mean, which makes the step after it the half
    step from a face). The directions that share a dominant axis are swept together, each turned (its
    grid flipped) so that it runs toward increasing indices."""

    def __init__(
        self, extinction: np.ndarray, dirs: np.ndarray, h: float, medium: np.ndarray | None = None
    ) -> None:
        self.dirs = np.asarray(dirs, np.float64)
        inside = np.ones(np.shape(extinction), bool) if medium is None else np.asarray(medium, bool)
        extinction = np.where(inside, extinction, 0.0)  # an occluder's face is the grid's face
        self.shape = np.shape(extinction)
        dominant = np.argmax(np.abs(self.dirs), axis=1)
        self.groups = []
        for a in range(3):
            index = np.flatnonzero(dominant == a)
            if index.size == 0:
                continue
            u, v = (i for i in range(3) if i != a)
            w = self.dirs[index]
            order = [a, u, v]
            flips = [(bool(x[a] < 0), bool(x[u] < 0), bool(x[v] < 0)) for x in w]
            ext = _oriented(
                np.broadcast_to(
                    np.transpose(extinction, order), (len(index), *np.transpose(extinction, order).shape)
                ),
                flips,
            )
            du, dv = (np.abs(w[:, i] / w[:, a])[:, None, None, None] for i in (u, v))
            corners = ((1 - du) * (1 - dv), du * (1 - dv), (1 - du) * dv, du * dv)
            step = np.broadcast_to((h / np.abs(w[:, a]))[:, None, None, None], ext.shape).copy()
            step[:, 0] *= 0.5
            c_mean = ext.copy()
            c_mean[:, 1:] = 0.5 * (ext[:, 1:] + _upwind(ext[:, :-1], corners))
            tau = c_mean * step
            reach = np.where(tau > 1e-7, -np.expm1(-tau) / np.maximum(c_mean, 1e-300), step)
            keep = _oriented(np.broadcast_to(np.transpose(inside, order), ext.shape), flips)
            self.groups.append((index, order, flips, corners, np.exp(-tau), reach, keep))

    def __call__(self, source: np.ndarray) -> np.ndarray:
        """The radiance (n x grid) of the volume sources ``source`` (n x grid, radiance per mm)."""
        out = np.zeros_like(source, dtype=np.float64)
        for index, order, flips, corners, decay, reach, keep in self.groups:
            src = _oriented(np.transpose(source[index], [0] + [1 + i for i in order]), flips)
            gain = src.copy()
            gain[:, 1:] = 0.5 * (src[:, 1:] + _upwind(src[:, :-1], corners))
            gain *= reach
            plane = tuple(c[:, 0] for c in corners)
            rad = np.empty_like(gain)
            rad[:, 0] = np.where(keep[:, 0], gain[:, 0], 0.0)
            for i in range(1, rad.shape[1]):
                rad[:, i] = np.where(
                    keep[:, i], _upwind(rad[:, i - 1], plane) * decay[:, i] + gain[:, i], 0.0
                )
            out[index] = np.transpose(_oriented(rad, flips), [0] + [1 + order.index(i) for i in range(3)])
        return out


def phase_matrix(dirs: np.ndarray, g: float) -> np.ndarray:
    """The discrete HG phase function between ``dirs`` (n x 3): ``P[j, k]``, the share of the light
    along ``k`` that a scattering sends along ``j``, ``HG_g(w_j . w_k)`` normalised by rows and columns
    (:data:`SINKHORN` times), so that every row and every column sums to 1."""
    phase = HenyeyGreenstein(g).pdf(dirs @ dirs.T)
    for _ in range(SINKHORN):
        phase /= np.sum(phase, axis=0, keepdims=True)
        phase /= np.sum(phase, axis=1, keepdims=True)
    return phase


@dataclass(frozen=True)
class OrdinatesField:
    """The diffuse radiance (n x grid) along :attr:`dirs` (n x 3), and how the solve went."""

    radiance: np.ndarray
    dirs: np.ndarray
    generations: int
    seconds: float

    @property
    def fluence(self) -> np.ndarray:
        """``sum_k (4 pi / n) L_k`` on the grid."""
        return np.sum(self.radiance, axis=0) * (4.0 * np.pi / len(self.dirs))


def solve_ordinates(
    source: np.ndarray,
    light_dirs: np.ndarray,
    scattering: np.ndarray,
    extinction: np.ndarray,
    g: float,
    h: float,
    n: int = 64,
    medium: np.ndarray | None = None,
) -> OrdinatesField:
    """The diffuse radiance of a beam whose scattering ``source`` (grid, ``b (1 - f) R`` per mm) leaves
    along the HG lobe of mean cosine ``g`` about ``light_dirs`` (3 x grid, unit, the light's direction of
    travel), in a medium of ``scattering`` (``b (1 - f)``) and ``extinction`` (``c*``; both 1/mm, grid)
    scattering by that same lobe; cubic voxels of ``h`` mm, ``n`` directions, ``medium`` the voxels
    outside occluders (default all; occluders are black: :class:`Sweeps`)."""
    q = np.asarray(source, np.float64)
    inside = np.ones(q.shape, bool) if medium is None else np.asarray(medium, bool)
    for name, value in (("scattering", scattering), ("extinction", extinction), ("medium", inside)):
        if np.shape(value) != q.shape:
            raise ValueError(f"{name} shape = {np.shape(value)}; valid: {q.shape} (the source's)")
    if np.shape(light_dirs) != (3, *q.shape):
        raise ValueError(f"light_dirs shape = {np.shape(light_dirs)}; valid: {(3, *q.shape)}")
    if not -1.0 < g < 1.0:
        raise ValueError(f"g = {g!r}; valid: -1 < g < 1")
    h = check_positive("h", h, "mm")
    if q.ndim != 3 or q.size * n > MAX_VALUES:
        raise ValueError(
            f"source shape {q.shape} with {n} directions; valid: a 3-D grid with voxels x directions <= "
            f"{MAX_VALUES} (MAX_VALUES)"
        )
    t = time.perf_counter()
    dirs = directions(n)
    weight = 4.0 * np.pi / len(dirs)
    b = np.where(inside, np.asarray(scattering, np.float64), 0.0)
    c = np.asarray(extinction, np.float64)
    emit = HenyeyGreenstein(g).pdf(np.einsum("jc,c...->j...", dirs, light_dirs))
    emit /= weight * np.sum(emit, axis=0, keepdims=True)
    phase = phase_matrix(dirs, g)
    src = np.where(inside, q, 0.0)[None] * emit
    sweeps = Sweeps(c, dirs, h, inside)
    total = np.zeros_like(src)
    powers: list[float] = []
    rad = src
    while len(powers) < MAX_GENERATIONS:
        rad = np.where(inside[None], sweeps(src), 0.0)
        total += rad
        powers.append(float(np.sum(b[None] * rad)))
        if powers[-1] <= TOLERANCE * sum(powers):
            break
        src = b[None] * np.tensordot(phase, rad, axes=(1, 0))
    if len(powers) >= 2 and 0.0 < powers[-1] < powers[-2]:
        ratio = powers[-1] / powers[-2]
        total += rad * (ratio / (1.0 - ratio))
    return OrdinatesField(total, dirs, len(powers), time.perf_counter() - t)


def camera_radiance(field: OrdinatesField, camera_dirs: np.ndarray, f: float, g: float) -> np.ndarray:
    """The radiance (grid) that a unit scattering coefficient at each voxel sends along ``camera_dirs``
    (3 x grid, unit, toward the camera) out of ``field``, with the split phase ``f delta + (1 - f)
    HG_g``: ``(1 - f) sum_k w_k HG_g(w_k . w_c) L_k + f L(w_c)``."""
    n = len(field.dirs)
    mu = np.einsum("jc,c...->j...", field.dirs, camera_dirs)
    lobe = HenyeyGreenstein(g).pdf(mu)
    lobe /= np.sum(lobe, axis=0, keepdims=True)
    concentration = n / np.pi  # a spread of half the directions' spacing sqrt(4 pi / n)
    along = np.exp(concentration * (mu - 1.0))
    along /= np.sum(along, axis=0, keepdims=True)
    return np.sum(((1.0 - f) * lobe + f * along) * field.radiance, axis=0)
