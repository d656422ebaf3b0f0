"""A plain numpy implementation of the engine's photon walk, for benchmarks and cross-checks.

The same physics as :mod:`mspsf.mc.engine` for a homogeneous tank (exponential free flights,
Henyey-Greenstein or isotropic scattering, absorption by weight, Russian roulette, the max-events
guard) with the ``slice`` tally and the escape balance, written the way one would in numpy: arrays
of the photons still walking, compacted after every step. It shares no code with the engine
(its own sampling, its own random numbers: ``numpy.random.Generator``), so agreement between the
two is an independent check. Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from mspsf.mc.tallies import FACES, TallyGrid
from mspsf.scene import HenyeyGreenstein, Tank

__all__ = ["NumpyWalkResult", "numpy_walk"]


@dataclass
class NumpyWalkResult:
    """Tallies per launched photon: ``slice`` (z, x) in 1/mm^3, escape fractions, absorbed fraction."""

    photons: int
    slice: np.ndarray
    escaped: dict[str, float]
    absorbed: float
    roulette_balance: float
    truncated_photons: int
    events: int
    seconds: float


def _sample_cos(g: float, u: np.ndarray) -> np.ndarray:
    if abs(g) < 1e-4:
        return 1.0 - 2.0 * u
    s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u)
    return np.clip((1.0 + g * g - s * s) / (2.0 * g), -1.0, 1.0)


def _scatter(d: np.ndarray, cos: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """Rotate the rows of ``d`` (unit vectors) by polar angle arccos(cos) and azimuth phi."""
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    sin = np.sqrt(np.maximum(0.0, 1.0 - cos * cos))
    cp, sp = np.cos(phi), np.sin(phi)
    near_pole = np.abs(z) > 0.99999
    denom = np.sqrt(np.where(near_pole, 1.0, 1.0 - z * z))
    out = np.empty_like(d)
    out[:, 0] = sin * (x * z * cp - y * sp) / denom + x * cos
    out[:, 1] = sin * (y * z * cp + x * sp) / denom + y * cos
    out[:, 2] = -sin * cp * denom + z * cos
    pole = np.flatnonzero(near_pole)
    if pole.size:
        sign = np.sign(z[pole])
        out[pole, 0] = sin[pole] * cp[pole]
        out[pole, 1] = sin[pole] * sp[pole]
        out[pole, 2] = sign * cos[pole]
    return out


def numpy_walk(
    tank: Tank,
    photons: int,
    seed: int,
    max_angle: float | None = 5.0,
    grid: TallyGrid | None = None,
    max_events: int = 100_000,
    roulette: float = 1e-2,
) -> NumpyWalkResult:
    """Walk ``photons`` photons through a homogeneous ``tank`` with numpy (float64).

    >>> from mspsf.scene import Medium
    >>> r = numpy_walk(Tank(Medium(0.01, 0.1), length=10.0, width=20.0, height=20.0), 1000, seed=0)
    >>> abs(sum(r.escaped.values()) + r.absorbed + r.roulette_balance - 1) < 1e-9
    True
    """
    if tank.density is not None:
        raise ValueError("numpy_walk simulates homogeneous tanks only (tank.density must be None)")
    start = time.perf_counter()
    g = (grid or TallyGrid()).resolve(tank)
    rng = np.random.default_rng(seed)
    medium = tank.medium
    a, b = medium.absorption, medium.scattering
    c = a + b
    albedo = b / c if c > 0 else 0.0
    hg = medium.phase.g if isinstance(medium.phase, HenyeyGreenstein) else 0.0
    cos_max = -2.0 if max_angle is None else math.cos(math.radians(max_angle))
    lo = np.array([0.0, -tank.width / 2, -tank.height / 2])
    hi = np.array([tank.length, tank.width / 2, tank.height / 2])

    n = int(photons)
    pos = np.zeros((n, 3))
    if tank.beam.radius > 0:
        r = tank.beam.radius * np.sqrt(rng.random(n))
        phi = 2 * math.pi * rng.random(n)
        pos[:, 1], pos[:, 2] = r * np.cos(phi), r * np.sin(phi)
    d = np.zeros((n, 3))
    d[:, 0] = 1.0
    w = np.ones(n)
    events = np.zeros(n, dtype=np.int64)
    slice_sum = np.zeros(g.nz * g.nx)
    escaped = np.zeros(len(FACES))
    absorbed = killed = gained = 0.0
    truncated = 0
    total_events = 0
    while n:
        t = -np.log1p(-rng.random(n)) / c if c > 0 else np.full(n, np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            dist = np.where(d >= 0, hi - pos, pos - lo) / np.abs(d)
        dist = np.nan_to_num(dist, nan=np.inf)
        axis = np.argmin(dist, axis=1)
        t_exit = dist[np.arange(n), axis]
        out = t >= t_exit
        if out.any():
            face = 2 * axis[out] + (d[out, axis[out]] >= 0)
            np.add.at(escaped, face, w[out])
        keep = ~out
        pos, d, w, events, t = pos[keep] + d[keep] * t[keep, None], d[keep], w[keep], events[keep], t[keep]
        n = pos.shape[0]
        if not n:
            break
        ws = w * albedo
        absorbed += float(np.sum(w - ws))
        if albedo == 0:
            break
        bx = (pos[:, 0] / g.dx).astype(np.int64)
        bz = np.floor((pos[:, 2] - g.z0) / g.dz).astype(np.int64)
        tally = (np.abs(pos[:, 1]) < g.dy / 2) & (bz >= 0) & (bz < g.nz) & (bx < g.nx) & (d[:, 0] >= cos_max)
        slice_sum += np.bincount(bz[tally] * g.nx + bx[tally], weights=ws[tally], minlength=slice_sum.size)
        d = _scatter(d, _sample_cos(hg, rng.random(n)), 2 * math.pi * rng.random(n))
        d /= np.linalg.norm(d, axis=1)[:, None]
        w = ws
        events += 1
        total_events += n
        alive = np.ones(n, dtype=bool)
        if roulette > 0 and albedo < 1:
            play = w < roulette
            if play.any():
                survive = rng.random(int(play.sum())) * roulette < w[play]
                idx = np.flatnonzero(play)
                killed += float(w[idx[~survive]].sum())
                gained += float((roulette - w[idx[survive]]).sum())
                w[idx[survive]] = roulette
                alive[idx[~survive]] = False
        stop = events >= max_events
        truncated += int(np.sum(stop & alive))
        alive &= ~stop
        pos, d, w, events = pos[alive], d[alive], w[alive], events[alive]
        n = pos.shape[0]
    scale = 1.0 / photons
    return NumpyWalkResult(
        photons=int(photons),
        slice=slice_sum.reshape(g.nz, g.nx) * scale / g.voxel_volume,
        escaped={f: float(v) * scale for f, v in zip(FACES, escaped, strict=True)},
        absorbed=absorbed * scale,
        roulette_balance=(killed - gained) * scale,
        truncated_photons=truncated,
        events=total_events,
        seconds=time.perf_counter() - start,
    )
