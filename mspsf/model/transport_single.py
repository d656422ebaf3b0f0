"""The once-scattered light of a pencil beam in a slab, exactly, averaged over (annulus, x) bins (numpy).

A beam of unit power enters the slab ``0 <= x <= length`` at the origin along +x. Its first scattering
events lie on the axis with density ``b exp(-c x')`` per mm; from x' a photon scattered by the angle
Theta reaches the point (x, r) after ``d = r / sin(Theta)``. With ``tan(Theta / 2) = exp(t)`` (so
``cos Theta = -tanh t``, ``x' = x + r sinh t``, ``d = r cosh t``) the exponent ``c x' + c d`` becomes
``c x + c r e^t`` and the once-scattered fluence is

    phi_1(x, r) = (b / r) exp(-c x) int p(-tanh t) exp(-c r e^t) / cosh(t) dt,

over ``0 <= x + r sinh t <= length``; its part within the cone ``Theta <= max_angle`` (the direction
filter of the paper's estimator) is the same integral over ``t <= ln tan(max_angle / 2)``. The annulus
average multiplies by ``2 pi r`` and divides by the annulus area, so the 1/r cusp cancels and the
radial integral at fixed t is elementary; one quadrature in t per x node remains (composite
Gauss-Legendre, exact to about 1e-6 of a bin, checked against ``scipy.integrate.dblquad`` in the tests).
Lengths in mm, coefficients in 1/mm, fluence per unit launched power in 1/mm^2.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import NDArray

from mspsf.model._validation import check_medium
from mspsf.scene import Medium

__all__ = ["T_PANELS", "single_scattered_bins"]

T_RANGE = 18.0
"""The t integral runs over |t| <= T_RANGE (the integrand falls like e^(-2 |t|) beyond the geometry)."""
T_PANELS = 12
"""Gauss-Legendre panels (8 nodes each) on each interval between the integrand's kinks in t."""
_T_NODES, _T_WEIGHTS = np.polynomial.legendre.leggauss(8)
_X_NODES, _X_WEIGHTS = np.polynomial.legendre.leggauss(4)


def _interval_rule(lo: NDArray[np.float64], hi: NDArray[np.float64], panels: int):
    """Composite Gauss-Legendre nodes and weights on [lo, hi] for each row: shapes (rows, panels * 8)."""
    frac = np.linspace(0.0, 1.0, panels + 1)
    p_lo = lo[:, None] + (hi - lo)[:, None] * frac[None, :-1]
    width = (hi - lo)[:, None] / panels
    t = (p_lo[:, :, None] + (_T_NODES + 1.0)[None, None, :] * width[:, :, None] / 2.0).reshape(lo.size, -1)
    w = np.broadcast_to(_T_WEIGHTS[None, None, :] * width[:, :, None] / 2.0, (lo.size, panels, 8))
    return t, w.reshape(lo.size, -1)


def _encircled(
    medium: Medium, radii: NDArray[np.float64], x: float, length: float, cut: float | None, panels: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``int_{r < R} phi_1 dA`` (dimensionless) and its part within the cone, for each R in ``radii`` > 0.

    ``int_{r<R} phi_1 dA = 2 pi b exp(-c x) int dt f(t) int_0^min(R, reach(t)) exp(-c r e^t) dr`` with
    ``f = p(-tanh t) / cosh t`` and ``reach(t)`` the radius at which the slab's face cuts the line of
    sight. The integrand has kinks where ``reach(t) = R`` (at ``t = -asinh(x / R)`` and
    ``asinh((length - x) / R)``) and the cone's edge ``t = cut``: each interval between them gets its own
    composite Gauss-Legendre rule.
    """
    c = medium.extinction
    breaks = [np.full(radii.size, -T_RANGE), -np.arcsinh(x / radii), np.arcsinh((length - x) / radii)]
    if cut is not None:
        breaks.append(np.full(radii.size, cut))
    breaks.append(np.full(radii.size, T_RANGE))
    edges = np.sort(np.clip(np.stack(breaks, axis=1), -T_RANGE, T_RANGE), axis=1)
    total = np.zeros(radii.size)
    cone = np.zeros(radii.size)
    for i in range(edges.shape[1] - 1):
        lo, hi = edges[:, i], edges[:, i + 1]
        t, w = _interval_rule(lo, hi, panels)
        with np.errstate(divide="ignore", over="ignore"):
            reach = np.where(t < 0, x / np.sinh(-t), (length - x) / np.sinh(t))
        upper = np.minimum(radii[:, None], np.where(t == 0, np.inf, reach))
        rate = c * np.exp(t)
        radial = upper if c == 0.0 else -np.expm1(-rate * upper) / rate
        shape = medium.phase.pdf(-np.tanh(t)) / np.cosh(t)
        piece = np.sum(w * shape * radial, axis=1)
        total += piece
        if cut is None:
            cone += piece
        else:
            cone += np.where((lo + hi) / 2.0 < cut, piece, 0.0)
    scale = 2.0 * math.pi * medium.scattering * math.exp(-c * x)
    return scale * total, scale * cone


def single_scattered_bins(
    medium: Medium,
    length: float,
    r_edges: NDArray[np.float64],
    x_edges: NDArray[np.float64],
    max_angle: float | None,
    *,
    panels: int = T_PANELS,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Once-scattered fluence (1/mm^2) and filtered event density (1/mm^3) per (annulus, x) bin.

    ``r_edges`` (mm) start at 0, ``x_edges`` (mm) lie in [0, length]; ``max_angle`` (rad) is the cone
    half-angle of the filter, None for no filter (then the event density is b times the fluence).
    Returns two arrays of shape (len(r_edges) - 1, len(x_edges) - 1): bin means per unit launched power
    (the difference of the encircled powers over the annulus area, averaged over 4 Gauss points in x).
    The event density counts the scattering events (rate b) of photons arriving inside the cone.
    """
    medium = check_medium(medium)
    cut = None if max_angle is None else math.log(math.tan(max_angle / 2.0))
    area = math.pi * np.diff(r_edges**2)
    radii = r_edges[1:]
    fluence = np.zeros((r_edges.size - 1, x_edges.size - 1))
    filtered = np.zeros_like(fluence)
    for j, (x_lo, x_hi) in enumerate(itertools.pairwise(x_edges)):
        for node, weight in zip(_X_NODES, _X_WEIGHTS, strict=True):
            x = x_lo + (node + 1.0) * (x_hi - x_lo) / 2.0
            total, cone = _encircled(medium, radii, x, length, cut, panels)
            fluence[:, j] += weight / 2.0 * np.diff(total, prepend=0.0) / area
            filtered[:, j] += weight / 2.0 * np.diff(cone, prepend=0.0) / area
    return fluence, medium.scattering * filtered
