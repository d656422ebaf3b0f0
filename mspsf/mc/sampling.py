"""Random sampling for the photon walk: seeding, free flights, phase functions, directions.

Every function here works on any Dr.Jit float array type (``drjit.llvm.Float``,
``drjit.cuda.Float``, the AD variants Mitsuba uses, ...): it builds nothing but arithmetic on its
inputs, so the engine traces it into its kernel and the chi-square tests call exactly the same
code. Directions are passed as component triples ``(x, y, z)`` of unit vectors. Lengths in mm,
coefficients in 1/mm. Nothing here imports Mitsuba: the Mitsuba-based reference engine must share
no sampling code with this one.
"""

from __future__ import annotations

import math
from typing import Any

import drjit as dr

from mspsf.scene import HenyeyGreenstein, Isotropic, PhaseFunction

__all__ = [
    "ISOTROPIC_G",
    "free_flight",
    "orthonormal_frame",
    "phase_pdf",
    "rotate",
    "sample_direction",
    "sample_hg_cos",
    "sample_hg_one_minus_cos",
    "sample_isotropic_cos",
    "sample_phase_angle",
    "sample_phase_cos",
    "seed_key",
    "tea",
]

ISOTROPIC_G = 1e-4
"""Below this ``|g|`` the Henyey-Greenstein inversion loses precision; it is sampled as isotropic
(the pdfs differ by at most ``3 |g|`` relative there)."""


def _mix64(value: int) -> int:
    """SplitMix64 finaliser of a Python integer (host side)."""
    value = (value + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    value = ((value ^ (value >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    value = ((value ^ (value >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return value ^ (value >> 31)


def seed_key(seed: int, batch: int) -> tuple[int, int]:
    """The two 32-bit keys of batch ``batch`` of a run with ``seed``: a fixed hash of (seed, batch).

    >>> seed_key(0, 0) != seed_key(0, 1) != seed_key(1, 0)
    True
    """
    value = _mix64(_mix64(int(seed)) ^ (int(batch) * 0xD1B54A32D192ED03 & 0xFFFFFFFFFFFFFFFF))
    return value & 0xFFFFFFFF, value >> 32


def tea(v0: Any, v1: Any, rounds: int = 4) -> tuple[Any, Any]:
    """Tiny Encryption Algorithm on two unsigned 32-bit arrays; used to decorrelate RNG streams."""
    total = type(v0)(0)
    for _ in range(rounds):
        total = total + 0x9E3779B9
        v0 = v0 + (((v1 << 4) + 0xA341316C) ^ (v1 + total) ^ ((v1 >> 5) + 0xC8013EA4))
        v1 = v1 + (((v0 << 4) + 0xAD90777D) ^ (v0 + total) ^ ((v0 >> 5) + 0x7E95761E))
    return v0, v1


def free_flight(u: Any, inv_extinction: float) -> Any:
    """Exponential free-flight distance (mm) for ``u`` uniform in [0, 1) and ``1 / c`` in mm.

    ``-log(1 - u) / c``; ``inv_extinction = inf`` (c = 0) must be handled by the caller.
    """
    return -dr.log(1.0 - u) * inv_extinction


def sample_isotropic_cos(u: Any) -> Any:
    """Cosine of an isotropic scattering angle: uniform on [-1, 1]."""
    return dr.fma(-2.0, u, 1.0)


def sample_hg_one_minus_cos(g: float, u: Any) -> Any:
    """``1 - cos`` of a Henyey-Greenstein scattering angle with mean cosine ``g``, exact inversion.

    Written as the product ``(1 - g) (1 - u) (s + 1 - g) / (1 - g + 2 g u)`` with
    ``s = (1 - g^2) / (1 - g + 2 g u)``, which equals ``1 - (1 + g^2 - s^2) / (2 g)`` but keeps its
    relative precision at small angles (the textbook form loses it to cancellation: in float32 its
    cosines near 1 are off by ~1e-7, i.e. angles below ~0.03 deg are garbled). For
    ``|g| < ISOTROPIC_G`` the isotropic sampler is used.
    """
    g = float(g)
    if abs(g) < ISOTROPIC_G:
        return 2.0 * u
    denominator = dr.fma(2.0 * g, u, 1.0 - g)
    inv = 1.0 / denominator
    s = (1.0 - g * g) * inv
    return dr.clip((1.0 - g) * (1.0 - u) * (s + (1.0 - g)) * inv, 0.0, 2.0)


def sample_hg_cos(g: float, u: Any) -> Any:
    """Cosine of a Henyey-Greenstein scattering angle with mean cosine ``g`` (see
    :func:`sample_hg_one_minus_cos`): ``cos = (1 + g^2 - ((1 - g^2) / (1 - g + 2 g u))^2) / (2 g)``."""
    return 1.0 - sample_hg_one_minus_cos(g, u)


def sample_phase_angle(phase: PhaseFunction, u: Any) -> tuple[Any, Any]:
    """``(cos, sin)`` of the scattering angle drawn from ``phase`` with one uniform variate ``u``.

    The sine comes from ``1 - cos`` (``sin^2 = (1 - cos)(1 + cos)``), so it is accurate to float32
    rounding even for the tiny angles of strongly forward phase functions.
    """
    if isinstance(phase, HenyeyGreenstein):
        omc = sample_hg_one_minus_cos(phase.g, u)
    elif isinstance(phase, Isotropic):
        omc = 2.0 * u
    else:
        raise ValueError(f"phase = {phase!r} is not supported; valid: HenyeyGreenstein(g) or Isotropic()")
    return 1.0 - omc, dr.sqrt(dr.maximum(omc * (2.0 - omc), 0.0))


def sample_phase_cos(phase: PhaseFunction, u: Any) -> Any:
    """Cosine of the scattering angle drawn from ``phase`` with one uniform variate ``u``."""
    return sample_phase_angle(phase, u)[0]


def phase_pdf(phase: PhaseFunction, cos: Any) -> Any:
    """Phase-function density per steradian at the scattering-angle cosine ``cos``."""
    if isinstance(phase, Isotropic) or (isinstance(phase, HenyeyGreenstein) and phase.g == 0.0):
        return dr.zeros(type(cos), dr.width(cos)) + 1.0 / (4.0 * math.pi)
    g = float(phase.g)
    denominator = dr.fma(-2.0 * g, cos, 1.0 + g * g)
    return (1.0 - g * g) / (4.0 * math.pi) * dr.rsqrt(denominator) / denominator


def orthonormal_frame(nx: Any, ny: Any, nz: Any) -> tuple[tuple[Any, Any, Any], tuple[Any, Any, Any]]:
    """Two unit vectors completing the unit vector n to a right-handed orthonormal basis.

    Branch-free construction of Duff et al., "Building an orthonormal basis, revisited" (JCGT 2017).
    """
    sign = dr.copysign(1.0, nz)
    a = -1.0 / (sign + nz)
    b = nx * ny * a
    s = (dr.fma(sign * nx * nx, a, 1.0), sign * b, -sign * nx)
    t = (b, dr.fma(ny * ny, a, sign), -ny)
    return s, t


def rotate(d: tuple[Any, Any, Any], cos: Any, u: Any, sin: Any = None) -> tuple[Any, Any, Any]:
    """The unit vector at polar angle ``arccos(cos)`` from ``d`` and azimuth ``2 pi u`` about it.

    ``sin`` (>= 0) may be given for precision at small angles; else it is ``sqrt(1 - cos^2)``. The
    result is renormalised, so float32 rounding does not accumulate over many scatterings.
    """
    dx, dy, dz = d
    (sx, sy, sz), (tx, ty, tz) = orthonormal_frame(dx, dy, dz)
    if sin is None:
        sin = dr.safe_sqrt(dr.fma(-cos, cos, 1.0))
    sin_phi, cos_phi = dr.sincos(u * (2.0 * math.pi))
    a = sin * cos_phi
    b = sin * sin_phi
    ox = dr.fma(sx, a, dr.fma(tx, b, dx * cos))
    oy = dr.fma(sy, a, dr.fma(ty, b, dy * cos))
    oz = dr.fma(sz, a, dr.fma(tz, b, dz * cos))
    norm = dr.rsqrt(dr.fma(ox, ox, dr.fma(oy, oy, oz * oz)))
    return ox * norm, oy * norm, oz * norm


def sample_direction(phase: PhaseFunction, d: tuple[Any, Any, Any], u1: Any, u2: Any) -> tuple[Any, Any, Any]:
    """New direction after scattering from direction ``d``: polar angle from ``phase`` (``u1``),
    uniform azimuth (``u2``). This is the function the engine calls at every scattering event.
    """
    cos, sin = sample_phase_angle(phase, u1)
    return rotate(d, cos, u2, sin)
