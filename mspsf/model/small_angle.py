"""The small-angle approximation (SAA) of the beam spread function of a pencil beam (numpy/scipy only).

A pencil beam enters a homogeneous medium (a, b, c = a + b in 1/mm) at depth 0 along the axis. In the
SAA (docs/small_angle.md) the irradiance on the plane at depth ``z`` (mm) has the Hankel transform

    E~(nu, z) = exp(-c z + b int_0^z P~(nu s) ds) = exp(-c z + tau G(nu z)),   tau = b z,

with ``P~`` the 2-D Fourier (Hankel) transform of the phase function read as a density over the
plane of the angle vector (normalised ``P~(0) = 1``) and ``G(u) = (1/u) int_0^u P~(v) dv``. Expanding
the exponential in powers of ``tau G`` splits the beam into

* the **uncollided** beam, a delta on the axis of weight ``e^{-c z}`` (kept apart, never binned);
* the **once-scattered** light, ``E1(r) = e^{-c z} (b / r) int_{r/z}^pi p(theta) dtheta``, computed here
  in real space from the planar density ``p`` (exact in the SAA, no transform);
* the **rest** (twice and more), ``E~ - e^{-cz}(1 + tau G)``, transformed back with FFTLog
  (:func:`scipy.fft.fht`) on a log grid. ``G`` is computed by quadrature of
  ``2 pi int p(theta) IJ0(u theta) dtheta / u`` with ``IJ0(x) = int_0^x J0`` (:func:`scipy.special.itj0y0`).

Everything depends on ``r`` and ``z`` through the apparent angle ``theta = r / z`` and ``tau``:
``z^2 E(r, z) = e^{-cz} H(r / z; tau)``, so one transform per depth serves every radius.

**Angles near pi.** The plane of the angle vector has no edge, the sphere of directions ends at pi.
``angles="sphere"`` (default) maps a deflection by the polar angle theta to a planar vector of length
theta keeping its probability: ``p(theta) = P(theta) sin(theta) / theta`` on ``theta <= pi`` (zero
beyond), which integrates to one and has the exact ``<theta^2>`` of eq. 2 (0.24333 for HG g = 0.9).
``angles="planar"`` is the literal small-angle reading ``p = P(theta)`` on ``theta <= pi``, renormalised
(by 1 / 1.0747 for g = 0.9); it over-weights large angles by ``theta / sin(theta)`` and its
``<theta^2>`` is 0.5238 for g = 0.9, more than twice eq. 2. Either way, several deflections add as
planar vectors, so a photon's accumulated angle may exceed pi: the SAA keeps it moving forward at a
steep slope, where a real photon would turn back. Nothing here models backscattering or the longer
paths of slanted photons (attenuation is ``e^{-c z}`` per unit depth).

:class:`GaussianSmallAngle` is a planar Gaussian phase function with closed-form answers, for checks.
Units: lengths mm, coefficients 1/mm, angles rad, irradiance per unit launched power (1/mm^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import fft, integrate, interpolate, optimize, special

from mspsf.model._angular import angular_pdf
from mspsf.model._quadrature import _graded, angle_rule, peak_width
from mspsf.model._validation import as_nonnegative_array, check_medium, check_phase, finish
from mspsf.scene import HenyeyGreenstein, Isotropic, Medium, check_positive

__all__ = [
    "ANGLES",
    "THETA_RANGE",
    "BeamSpread",
    "GaussianSmallAngle",
    "axis_mean",
    "beam_spread",
    "depth_averaged_transform",
    "encircled_power",
    "encircled_radius",
    "planar_mean_square_angle",
    "planar_phase",
    "rectangle_mean",
    "second_moment_radius",
]

Angles = Literal["sphere", "planar"]
ANGLES = ("sphere", "planar")
"""How a deflection by the polar angle theta becomes a planar angle vector (module docstring)."""

U_DECADES = (-8.0, 8.0)
"""The FFTLog grid of u = nu z (dimensionless), log10 range."""
U_PER_DECADE = 256
U_QUADRATURE_MAX = 2.0e3
"""Above this u, ``u G(u)`` is its limit ``2 pi int p dtheta`` (the difference is < 1e-11 for HG)."""
THETA_RANGE = (1.0e-5, 1.0e4)
"""Apparent angles r / z (rad) where the transform is accurate to ~1e-9 of the peak; outside: ValueError."""
_PANEL_ORDER = 10  # Gauss-Legendre points per panel of the IJ0 quadrature
_CUMULATIVE_POINTS = 4096  # log grid of the cumulative integrals of p on [1e-12, pi]


@dataclass(frozen=True)
class GaussianSmallAngle:
    """A planar Gaussian phase function ``p = exp(-theta^2 / m) / (pi m)``, ``m = <theta^2>`` (rad^2).

    Not a physical phase function (it ignores the sphere): the small-angle phase function whose SAA
    answers are closed forms, ``P~(nu) = exp(-m nu^2 / 4)``. Used to check the transforms.

    >>> GaussianSmallAngle(0.01).mean_square_angle
    0.01
    """

    mean_square_angle: float

    def __post_init__(self) -> None:
        m = check_positive("mean_square_angle", self.mean_square_angle, "rad^2")
        if m > 0.1:
            raise ValueError(
                f"mean_square_angle = {self.mean_square_angle!r} is too wide for a small-angle phase "
                "function; valid range: 0 < mean_square_angle <= 0.1 rad^2"
            )
        object.__setattr__(self, "mean_square_angle", m)


SmallAnglePhase = HenyeyGreenstein | Isotropic | GaussianSmallAngle


def _check_angles(angles: str) -> str:
    if angles not in ANGLES:
        raise ValueError(f"angles = {angles!r} is not valid; valid values: 'sphere', 'planar'")
    return angles


def _check_small_phase(phase: object) -> SmallAnglePhase:
    if isinstance(phase, GaussianSmallAngle):
        return phase
    return check_phase(phase)


def _support(phase: SmallAnglePhase) -> float:
    """The largest planar angle (rad) where p > 0 (numerically, for the Gaussian)."""
    if isinstance(phase, GaussianSmallAngle):
        return min(math.pi, 12.0 * math.sqrt(phase.mean_square_angle))
    return math.pi


def _raw_planar(phase: SmallAnglePhase, theta: NDArray[np.float64], angles: str) -> NDArray[np.float64]:
    if isinstance(phase, GaussianSmallAngle):
        m = phase.mean_square_angle
        return np.exp(-(theta**2) / m) / (math.pi * m)
    pdf = angular_pdf(phase, np.minimum(theta, math.pi))
    if angles == "sphere":
        pdf = pdf * np.sinc(theta / math.pi)  # sin(theta) / theta
    return np.where(theta <= math.pi, pdf, 0.0)


def _breaks(phase: SmallAnglePhase) -> list[float]:
    """Panel ends on [0, support] that resolve the phase function's forward peak."""
    top = _support(phase)
    if isinstance(phase, GaussianSmallAngle):
        return list(np.linspace(0.0, top, 13))
    ends = {0.0, top}
    width = peak_width(phase)
    if math.isfinite(width) and phase.mean_cosine > 0:
        ends.update(_graded(width))
    return sorted(ends)


@lru_cache(maxsize=64)
def _normalisation(phase: SmallAnglePhase, angles: str) -> float:
    if isinstance(phase, GaussianSmallAngle):
        return 1.0 - math.exp(-(_support(phase) ** 2) / phase.mean_square_angle)
    theta, weight = angle_rule(phase)
    return float(2.0 * math.pi * np.sum(weight * theta * _raw_planar(phase, theta, angles)))


def planar_phase(phase: SmallAnglePhase, theta: ArrayLike, angles: Angles = "sphere") -> NDArray[np.float64]:
    """The phase function as a density over the plane of the angle vector, 1/rad^2 (module docstring).

    Normalised: ``2 pi int_0^pi p(theta) theta dtheta = 1``; zero beyond pi.

    >>> round(float(planar_phase(HenyeyGreenstein(0.9), 0.0)), 2)  # = P(0) per steradian
    15.12
    """
    phase = _check_small_phase(phase)
    angles = _check_angles(angles)
    t = as_nonnegative_array("theta", theta, "rad")
    return _raw_planar(phase, t, angles) / _normalisation(phase, angles)


def _rule(phase: SmallAnglePhase) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    edges = np.array(_breaks(phase))
    x, w = np.polynomial.legendre.leggauss(20)
    half = np.diff(edges)[:, None] / 2
    centre = (edges[:-1] + edges[1:])[:, None] / 2
    return (centre + half * x).ravel(), (half * w).ravel()


def planar_mean_square_angle(phase: SmallAnglePhase, angles: Angles = "sphere") -> float:
    """``<theta^2> = 2 pi int p(theta) theta^3 dtheta`` of the planar density, rad^2.

    With ``angles="sphere"`` it equals eq. 2 (:func:`mspsf.model.mean_square_angle`).

    >>> round(planar_mean_square_angle(HenyeyGreenstein(0.9)), 5), round(
    ...     planar_mean_square_angle(HenyeyGreenstein(0.9), "planar"), 4)
    (0.24333, 0.5238)
    """
    phase = _check_small_phase(phase)
    angles = _check_angles(angles)
    theta, weight = _rule(phase)
    return float(2.0 * math.pi * np.sum(weight * theta**3 * planar_phase(phase, theta, angles)))


def _integral_of_j0_transform(
    phase: SmallAnglePhase, angles: str, u: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``u G(u) = 2 pi int p(theta) IJ0(u theta) dtheta`` for an array of u (dimensionless).

    Composite Gauss-Legendre: the phase function's own panels plus panels of at most half a period
    of J0 at the largest u of each block (blocks of u within a factor 2 share one node set).
    """
    top = _support(phase)
    x, w = np.polynomial.legendre.leggauss(_PANEL_ORDER)
    out = np.empty_like(u)
    block = np.floor(np.log2(np.maximum(u, 1.0))).astype(int)
    for level in np.unique(block):
        sel = block == level
        edges = set(_breaks(phase))
        edges.update(
            np.linspace(0.0, top, max(1, math.ceil(float(u[sel].max()) * top / math.pi)) + 1).tolist()
        )
        e = np.array(sorted(edges))
        half = np.diff(e)[:, None] / 2
        nodes = ((e[:-1] + e[1:])[:, None] / 2 + half * x).ravel()
        weights = (half * w).ravel() * planar_phase(phase, nodes, angles)
        out[sel] = (
            2.0 * math.pi * np.sum(special.itj0y0(u[sel][:, None] * nodes[None, :])[0] * weights, axis=1)
        )
    return out


@dataclass(frozen=True, eq=False)
class _Kernel:
    """Per phase function: the u grid with G(u), the conjugate theta grid, and p's cumulative integrals."""

    u: NDArray[np.float64]
    G: NDArray[np.float64]
    theta: NDArray[np.float64]
    dln: float
    offset: float
    tail: interpolate.CubicSpline  # log theta -> int_theta^pi p
    first_moment: interpolate.CubicSpline  # log theta -> int_0^theta t p(t) dt
    peak: float  # p(0), 1/rad^2
    support: float


@lru_cache(maxsize=32)
def _kernel(phase: SmallAnglePhase, angles: str) -> _Kernel:
    lo, hi = U_DECADES
    n = round((hi - lo) * U_PER_DECADE)
    dln = (hi - lo) * math.log(10.0) / n
    centre = 10.0 ** ((lo + hi) / 2)
    j = np.arange(n) - (n - 1) / 2
    u = centre * np.exp(j * dln)
    total = 2.0 * math.pi * _zeroth_moment(phase, angles)
    uG = np.full(n, total)
    small = u < U_QUADRATURE_MAX
    uG[small] = _integral_of_j0_transform(phase, angles, u[small])
    offset = float(fft.fhtoffset(dln, 0.0, initial=0.0))
    theta = math.exp(offset) / centre * np.exp(j * dln)
    # cumulative integrals of p on a log grid ending at the support (smooth in log theta)
    top = _support(phase)
    t = np.geomspace(1e-12, top, _CUMULATIVE_POINTS)
    logt = np.log(t)
    p = planar_phase(phase, t, angles)
    head = p[0] * t[0]  # int_0^t0 p, p constant there
    cum0 = head + integrate.cumulative_simpson(p * t, x=logt, initial=0.0)
    cum1 = 0.5 * p[0] * t[0] ** 2 + integrate.cumulative_simpson(p * t * t, x=logt, initial=0.0)
    tail = interpolate.CubicSpline(logt, cum0[-1] - cum0)
    first = interpolate.CubicSpline(logt, cum1)
    return _Kernel(u, uG / u, theta, dln, offset, tail, first, float(p[0]), top)


def _zeroth_moment(phase: SmallAnglePhase, angles: str) -> float:
    """``int_0^pi p(theta) dtheta`` (1/rad), the strength of the once-scattered 1/r cusp."""
    theta, weight = _rule(phase)
    return float(np.sum(weight * planar_phase(phase, theta, angles)))


def depth_averaged_transform(
    phase: SmallAnglePhase, u: ArrayLike, angles: Angles = "sphere"
) -> NDArray[np.float64]:
    """``G(u) = (1/u) int_0^u P~(v) dv`` (dimensionless; G(0) = 1), by the kernel's quadrature.

    ``P~(v) = 2 pi int_0^pi p(theta) J0(v theta) theta dtheta`` is the Hankel transform of
    :func:`planar_phase`; ``G`` is what the SAA's exponent needs (``b z G(nu z)``). Above
    :data:`U_QUADRATURE_MAX` it is its limit ``2 pi int p dtheta / u``.

    >>> float(depth_averaged_transform(HenyeyGreenstein(0.9), 1e-6).round(9))
    1.0
    """
    phase = _check_small_phase(phase)
    angles = _check_angles(angles)
    given = as_nonnegative_array("u", u)
    uu = np.atleast_1d(given).ravel()
    out = np.ones_like(uu)
    limit = uu >= U_QUADRATURE_MAX
    out[limit] = 2.0 * math.pi * _zeroth_moment(phase, angles) / uu[limit]
    inner = (uu > 0) & ~limit
    out[inner] = _integral_of_j0_transform(phase, angles, uu[inner]) / uu[inner]
    return finish(out.reshape(given.shape))


@dataclass(frozen=True)
class _Depth:
    """The SAA at one depth in similarity form: z^2 E(theta z) = H(theta), theta on the kernel grid."""

    depth: float
    uncollided: float  # e^{-c z}, the uncollided weight and the factor of every order
    tau: float
    kernel: _Kernel
    multiple: NDArray[np.float64]  # z^2 E_multiple on kernel.theta
    multiple_encircled: interpolate.CubicSpline  # log theta -> W_multiple(theta z)


def _depth(medium: Medium, depth: float, angles: str) -> _Depth:
    z = check_positive("depth", depth, "mm")
    k = _kernel(medium.phase, angles)
    tau = medium.scattering * z
    cz = medium.extinction * z
    x = tau * k.G
    if tau < 300.0:
        transform = math.exp(-cz) * (np.expm1(x) - x)
    else:  # e^{tau G} would overflow: keep the exponent together
        transform = np.exp(-medium.absorption * z - tau * (1.0 - k.G)) - math.exp(-cz) * (1.0 + x)
    h = fft.fht(transform * k.u, k.dln, 0.0, offset=k.offset) / (2.0 * math.pi * k.theta)
    logt = np.log(k.theta)
    encircled = integrate.cumulative_simpson(2.0 * math.pi * h * k.theta**2, x=logt, initial=0.0)
    return _Depth(z, math.exp(-cz), tau, k, h, interpolate.CubicSpline(logt, encircled))


def _apparent(r: NDArray[np.float64], depth: float) -> NDArray[np.float64]:
    theta = r / depth
    bad = (theta < THETA_RANGE[0]) | (theta > THETA_RANGE[1])
    if np.any(bad):
        first = float(r[bad].flat[0])
        raise ValueError(
            f"r = {first!r} mm is outside the valid range {THETA_RANGE[0] * depth:.3g} <= r <= "
            f"{THETA_RANGE[1] * depth:.3g} mm at depth {depth:g} mm (r / z in [{THETA_RANGE[0]:g}, "
            f"{THETA_RANGE[1]:g}] rad)"
        )
    return theta


def _once(d: _Depth, theta: NDArray[np.float64]) -> NDArray[np.float64]:
    k = d.kernel
    tail = np.where(theta < k.support, k.tail(np.log(np.minimum(theta, k.support))), 0.0)
    return d.uncollided * d.tau * tail / theta / d.depth**2


def _once_encircled(d: _Depth, theta: NDArray[np.float64]) -> NDArray[np.float64]:
    k = d.kernel
    t = np.minimum(theta, k.support)
    inside = k.first_moment(np.log(t)) + t * np.where(theta < k.support, k.tail(np.log(t)), 0.0)
    return d.uncollided * d.tau * 2.0 * math.pi * inside


def _multiple(d: _Depth, theta: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.interp(np.log(theta), np.log(d.kernel.theta), d.multiple) / d.depth**2


@dataclass(frozen=True, eq=False)
class BeamSpread:
    """The SAA irradiance of a pencil beam at one depth, per unit launched power.

    Attributes
    ----------
    depth : float
        Depth z in mm.
    r : ndarray
        Radii in mm.
    uncollided : float
        Weight of the uncollided delta on the axis, ``e^{-c z}`` (dimensionless power).
    once, multiple : ndarray
        Irradiance of the once-scattered light and of the rest at ``r``, 1/mm^2.
    once_power, multiple_power : float
        Their total powers, ``tau e^{-cz}`` and ``e^{-az} - e^{-cz} (1 + tau)`` (tau = b z).
    """

    depth: float
    r: NDArray[np.float64]
    uncollided: float
    once: NDArray[np.float64]
    multiple: NDArray[np.float64]
    once_power: float
    multiple_power: float

    @property
    def scattered(self) -> NDArray[np.float64]:
        """Irradiance of all scattered light (once + multiple), 1/mm^2."""
        return self.once + self.multiple


def _check_radii(r: ArrayLike) -> NDArray[np.float64]:
    rr = as_nonnegative_array("r", r, "mm")
    if np.any(rr == 0):
        raise ValueError(
            "r = 0.0 is on the axis, where the scattered irradiance diverges; valid range: r > 0 mm"
        )
    return rr


def beam_spread(medium: Medium, depth: float, r: ArrayLike, *, angles: Angles = "sphere") -> BeamSpread:
    """The SAA beam spread function E(r, z) of a pencil beam in ``medium`` at ``depth`` mm.

    Parameters
    ----------
    medium : Medium
        Homogeneous medium (a, b in 1/mm; HG or isotropic phase function).
    depth : float
        Depth z > 0 in mm.
    r : array_like
        Radii in mm, with ``r / depth`` in :data:`THETA_RANGE`.
    angles : {"sphere", "planar"}
        How polar angles become planar angle vectors (module docstring).

    Examples
    --------
    >>> m = Medium(0.0, 0.05, HenyeyGreenstein(0.9))
    >>> s = beam_spread(m, 100.0, [1.0, 10.0])
    >>> round(s.uncollided, 5), round(s.once_power + s.multiple_power + s.uncollided, 12)
    (0.00674, 1.0)
    """
    medium = check_medium(medium)
    angles = _check_angles(angles)
    d = _depth(medium, depth, angles)
    rr = _check_radii(r)
    theta = _apparent(rr, d.depth)
    once_power = d.tau * d.uncollided
    multiple_power = math.exp(-medium.absorption * d.depth) - d.uncollided * (1.0 + d.tau)
    return BeamSpread(
        d.depth, rr, d.uncollided, _once(d, theta), _multiple(d, theta), once_power, multiple_power
    )


def encircled_power(
    medium: Medium, depth: float, radius: ArrayLike, *, angles: Angles = "sphere"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Scattered power within ``radius`` mm of the axis at ``depth`` mm: (once-scattered, rest).

    The uncollided delta (weight ``e^{-cz}``) is not included. Once-scattered in closed form,
    ``2 pi b z e^{-cz} [int_0^t s p(s) ds + t int_t^pi p(s) ds]`` with ``t = radius / depth``.

    >>> m = Medium(0.0, 0.05, HenyeyGreenstein(0.9))
    >>> once, rest = encircled_power(m, 100.0, 9000.0)
    >>> round(float(once), 6), round(float(rest), 6)  # b z e^{-cz} and 1 - e^{-cz} (1 + b z)
    (0.03369, 0.959572)
    """
    medium = check_medium(medium)
    angles = _check_angles(angles)
    d = _depth(medium, depth, angles)
    theta = _apparent(_check_radii(radius), d.depth)
    return _once_encircled(d, theta), d.multiple_encircled(np.log(theta))


def rectangle_mean(
    medium: Medium,
    depth: float,
    y: tuple[float, float],
    z: ArrayLike,
    dz: float,
    *,
    angles: Angles = "sphere",
) -> NDArray[np.float64]:
    """Mean scattered irradiance (1/mm^2) over rectangles ``y0 <= y <= y1``, ``|z' - z_i| <= dz / 2``.

    The Monte Carlo's laser-plane bins are such rectangles (``y = (-dy/2, dy/2)``). For a radial
    function the integral over the rectangle ``[0, Y] x [0, Z]`` is ``(1/2 pi) int_0^{pi/2} W(R(phi))
    dphi`` with ``W`` the encircled power and ``R(phi)`` the distance to the rectangle's far edge, so
    every rectangle follows from four such corner integrals (signed), without ever evaluating the
    integrable 1/r cusp on the axis. Rectangles whose nearest point is farther than twice their
    diagonal from the axis are averaged with an 8 x 8 Gauss-Legendre rule of the point values
    instead (the corner integrals would there be small differences of large numbers).

    Parameters
    ----------
    y : (float, float)
        The rectangles' extent in y, mm (e.g. the laser plane ``(-dy/2, dy/2)``).
    z : array_like
        Centres of the rectangles in z, mm.
    dz : float
        Their width in z, mm.
    """
    medium = check_medium(medium)
    angles = _check_angles(angles)
    d = _depth(medium, depth, angles)
    y0, y1 = (float(v) for v in y)
    if not (math.isfinite(y0) and math.isfinite(y1) and y0 < y1):
        raise ValueError(f"y = {y!r} is not valid; expected (y0, y1) with y0 < y1 in mm")
    width = check_positive("dz", dz, "mm")
    zc = np.atleast_1d(np.asarray(z, dtype=np.float64))
    if not np.all(np.isfinite(zc)):
        raise ValueError("z holds non-finite values; expected rectangle centres in mm")
    z0, z1 = zc - width / 2, zc + width / 2
    near_y = 0.0 if y0 <= 0.0 <= y1 else min(abs(y0), abs(y1))
    near_z = np.where((z0 <= 0) & (z1 >= 0), 0.0, np.minimum(np.abs(z0), np.abs(z1)))
    far = np.hypot(near_y, near_z) > 2.0 * math.hypot(y1 - y0, width)
    out = np.empty_like(zc)
    phi, wphi = np.polynomial.legendre.leggauss(48)

    def corner(yy: float, zz: NDArray[np.float64]) -> NDArray[np.float64]:
        ay, az = abs(yy), np.abs(zz)
        result = np.zeros_like(az)
        ok = (ay > 0) & (az > 0)
        if ay > 0 and np.any(ok):
            a = az[ok]
            split = np.arctan2(a, ay)  # below it the far edge is y = Y, above z = Z
            lo_phi = 0.5 * split[:, None] * (phi + 1)
            hi_phi = split[:, None] + 0.5 * (math.pi / 2 - split)[:, None] * (phi + 1)
            r_lo = ay / np.cos(lo_phi)
            r_hi = a[:, None] / np.sin(hi_phi)
            w_lo = _encircled_scattered(d, r_lo) * (0.5 * split)[:, None]
            w_hi = _encircled_scattered(d, r_hi) * (0.5 * (math.pi / 2 - split))[:, None]
            result[ok] = np.sum((w_lo + w_hi) * wphi, axis=1) / (2.0 * math.pi)
        return np.sign(yy) * np.sign(zz) * result

    nearby = ~far
    if np.any(nearby):
        za, zb = z0[nearby], z1[nearby]
        total = corner(y1, zb) - corner(y0, zb) - corner(y1, za) + corner(y0, za)
        out[nearby] = total / ((y1 - y0) * width)
    if np.any(far):
        g, wg = np.polynomial.legendre.leggauss(8)
        yy = 0.5 * (y0 + y1) + 0.5 * (y1 - y0) * g
        zz = zc[far][:, None] + 0.5 * width * g[None, :]
        r = np.hypot(yy[None, :, None], zz[:, None, :])
        theta = _apparent(r, d.depth)
        values = _once(d, theta) + _multiple(d, theta)
        out[far] = np.sum(values * (wg[:, None] * wg[None, :]), axis=(1, 2)) / 4.0
    return out


def _encircled_scattered(d: _Depth, r: NDArray[np.float64]) -> NDArray[np.float64]:
    theta = _apparent(r, d.depth)
    return _once_encircled(d, theta) + d.multiple_encircled(np.log(theta))


def second_moment_radius(
    medium: Medium, depth: ArrayLike, *, scattered_only: bool = True, angles: Angles = "sphere"
) -> NDArray[np.float64]:
    """Root of the power-weighted radial second moment ``<rho^2>`` of the SAA beam, mm (closed form).

    Over all photons ``<rho^2> = b <theta^2> z^3 / 3`` for any a (the uncollided delta adds power but
    no moment); it is twice the variance in one lateral coordinate, ``b <theta^2> z^3 / 6``. Over the
    scattered light only (the Monte Carlo profiles' definition, default) the moment is divided by the
    scattered share ``1 - e^{-b z}`` of the power. ``<theta^2>`` is :func:`planar_mean_square_angle`.

    >>> m = Medium(0.0, 0.05, HenyeyGreenstein(0.9))
    >>> round(float(second_moment_radius(m, 120.0, scattered_only=False)), 2)  # sqrt(b <theta^2> z^3 / 3)
    83.71
    """
    medium = check_medium(medium)
    z = as_nonnegative_array("depth", depth, "mm")
    moment = medium.scattering * planar_mean_square_angle(medium.phase, angles) * z**3 / 3.0
    if scattered_only:
        share = -np.expm1(-medium.scattering * z)
        moment = np.divide(moment, share, out=np.full_like(z, np.nan), where=share > 0)
    return np.sqrt(moment)


def encircled_radius(medium: Medium, depth: float, fraction: float, *, angles: Angles = "sphere") -> float:
    """Radius (mm) holding ``fraction`` of the scattered power at ``depth`` (uncollided excluded).

    >>> m = Medium(0.0003, 0.05, HenyeyGreenstein(0.9))
    >>> r50 = encircled_radius(m, 120.0, 0.5)
    >>> once, rest = encircled_power(m, 120.0, [r50, 1e5])
    >>> round(float((once[0] + rest[0]) / (once[1] + rest[1])), 6)
    0.5
    """
    medium = check_medium(medium)
    if not (isinstance(fraction, (int, float)) and 0.0 < fraction < 1.0):
        raise ValueError(f"fraction = {fraction!r} is outside the valid range 0 < fraction < 1")
    d = _depth(medium, depth, _check_angles(angles))
    theta = d.kernel.theta[(d.kernel.theta >= THETA_RANGE[0]) & (d.kernel.theta <= 50.0)]
    power = _encircled_scattered(d, theta * d.depth)
    target = fraction * power[-1]
    i = int(np.searchsorted(power, target))
    if i == 0 or i >= power.size:
        return math.nan
    lo, hi = theta[i - 1] * d.depth, theta[i] * d.depth
    return float(
        optimize.brentq(
            lambda r: float(_encircled_scattered(d, np.array([r]))[0]) - target, lo, hi, xtol=1e-10
        )
    )


def axis_mean(
    medium: Medium, depth: ArrayLike, radius: float, *, angles: Angles = "sphere"
) -> NDArray[np.float64]:
    """Mean irradiance (1/mm^2) over the disc ``r < radius`` mm: uncollided plus scattered, per depth.

    ``(e^{-c z} + W(radius)) / (pi radius^2)``, the SAA's reading of the Monte Carlo's axis tally.

    >>> m = Medium(0.0003, 0.05, HenyeyGreenstein(0.9))
    >>> bool(axis_mean(m, [10.0, 100.0], 1.0)[0] > axis_mean(m, [10.0, 100.0], 1.0)[1])
    True
    """
    medium = check_medium(medium)
    angles = _check_angles(angles)
    rad = check_positive("radius", radius, "mm")
    z = np.atleast_1d(as_nonnegative_array("depth", depth, "mm"))
    out = np.empty_like(z)
    for i, zi in enumerate(z):
        d = _depth(medium, float(zi), angles)
        scattered = float(_encircled_scattered(d, np.array([rad]))[0])
        out[i] = (d.uncollided + scattered) / (math.pi * rad * rad)
    return out
