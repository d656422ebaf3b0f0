"""Diffusion theory of a pencil beam in a slab: the fluence at depth S and its lateral FWHM (numpy/scipy).

Where the light has scattered many times (depth S several transport mean free paths ``1 / mu_t'``,
``mu_t' = a + b (1 - g)``), a pencil beam entering a slab ``0 <= x <= length`` is described by the
diffusion equation with an isotropic point source at depth ``z0 = 1 / mu_t'`` (Farrell, Patterson and
Wilson, Med. Phys. 19 (1992) 879). The faces are extrapolated boundaries ``z_b = 2 D`` outside the
slab (no refractive-index mismatch, ``D = 1 / (3 mu_t')``); the fluence vanishes there, which the
method of images satisfies with the series of positive sources at ``2 n (length + 2 z_b) + z0`` and
negative ones at ``2 n (length + 2 z_b) - z0 - 2 z_b`` (Contini, Martelli and Zaccanti, Appl. Opt. 36
(1997) 4587), ``n = -N..N``::

    phi(r, S) ∝ sum_n [ exp(-mu_eff R+_n) / R+_n - exp(-mu_eff R-_n) / R-_n ],   mu_eff = sqrt(a / D),

``R_n`` the distance from the point at depth S and radius r to each source. Only the shape matters
here (the FWHM of the laser-plane profile ``phi(|z|, S)``). It is meaningless within a few transport
mean free paths of the entry, where the light is still collimated: there the small-angle
approximation (:mod:`mspsf.model.small_angle`) applies instead. Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize

from mspsf.model._validation import as_nonnegative_array, check_medium, finish
from mspsf.scene import Medium, check_positive

__all__ = ["IMAGE_PAIRS", "diffusion_axis", "diffusion_fluence", "diffusion_fwhm", "transport_depth"]

IMAGE_PAIRS = 3
"""Image pairs on each side of the slab (the terms fall off like the distance, n = 3 is < 1e-4 here)."""


def transport_depth(medium: Medium, depth: ArrayLike) -> NDArray[np.float64]:
    """``mu_t' S = (a + b (1 - g)) S``, the depth in transport mean free paths (dimensionless).

    >>> from mspsf.scene import HenyeyGreenstein
    >>> round(float(transport_depth(Medium(0.0, 0.3, HenyeyGreenstein(0.9)), 60.0)), 6)
    1.8
    """
    medium = check_medium(medium)
    s = as_nonnegative_array("depth", depth, "mm")
    g = medium.phase.mean_cosine
    return finish((medium.absorption + medium.scattering * (1.0 - g)) * s)


def _constants(medium: Medium) -> tuple[float, float, float]:
    g = medium.phase.mean_cosine
    reduced = medium.absorption + medium.scattering * (1.0 - g)
    if not reduced > 0:
        raise ValueError(f"medium = {medium!r} has no extinction; diffusion needs a + b (1 - g) > 0 1/mm")
    d = 1.0 / (3.0 * reduced)
    return 1.0 / reduced, 2.0 * d, math.sqrt(medium.absorption / d)


def diffusion_fluence(medium: Medium, r: ArrayLike, depth: float, length: float) -> NDArray[np.float64]:
    """Diffuse fluence at radius ``r`` (mm) and ``depth`` (mm) in a slab of ``length`` mm.

    Per unit source power the fluence is this sum divided by ``4 pi D`` (1/mm^2); the sum alone is
    returned (mm^-1), since the shape is what the FWHM needs.

    >>> from mspsf.scene import HenyeyGreenstein
    >>> m = Medium(0.0003, 1.0, HenyeyGreenstein(0.9))
    >>> phi = diffusion_fluence(m, [0.0, 50.0], 60.0, 184.0)
    >>> bool(phi[1] < phi[0])
    True
    """
    medium = check_medium(medium)
    rr = as_nonnegative_array("r", r, "mm")
    s = check_positive("depth", depth, "mm")
    slab = check_positive("length", length, "mm")
    if s > slab:
        raise ValueError(f"depth = {depth!r} mm is beyond the slab; valid range: 0 < depth <= {slab:g} mm")
    z0, zb, mu = _constants(medium)
    period = 2.0 * (slab + 2.0 * zb)
    total = np.zeros_like(rr)
    for n in range(-IMAGE_PAIRS, IMAGE_PAIRS + 1):
        for source, sign in ((n * period + z0, 1.0), (n * period - z0 - 2.0 * zb, -1.0)):
            distance = np.sqrt(rr * rr + (s - source) ** 2)
            total += sign * np.exp(-mu * distance) / distance
    return finish(total)


def diffusion_fwhm(medium: Medium, depth: ArrayLike, length: float) -> NDArray[np.float64]:
    """FWHM (mm) of the diffusion fluence across the beam at each depth (NaN if it never halves).

    The laser-plane profile is ``phi(|z|, S)``, so the FWHM is twice the radius where the fluence
    falls to half its value on the axis.

    >>> from mspsf.scene import HenyeyGreenstein
    >>> round(float(diffusion_fwhm(Medium(0.0003, 1.0, HenyeyGreenstein(0.9)), 60.0, 184.0)), 1)
    90.7
    """
    medium = check_medium(medium)
    depths = np.atleast_1d(as_nonnegative_array("depth", depth, "mm"))
    out = np.full(depths.shape, math.nan)
    for i, s in enumerate(depths.ravel()):
        axis = float(diffusion_fluence(medium, 0.0, float(s), length))
        if not axis > 0:
            continue

        def excess(radius: float, s: float = float(s), axis: float = axis) -> float:
            return float(diffusion_fluence(medium, radius, s, length)) - axis / 2.0

        far = 10.0 * (length + float(s))
        if excess(far) < 0:
            out.flat[i] = 2.0 * optimize.brentq(excess, 0.0, far, xtol=1e-9)
    return finish(out.reshape(np.shape(depth)) if np.ndim(depth) else out[0])


def diffusion_axis(medium: Medium, depth: ArrayLike, length: float, radius: float) -> NDArray[np.float64]:
    """The axis tally's reading (1/mm^2 per launched power): uncollided ``e^{-cS} / (pi radius^2)``
    plus the diffuse fluence of a unit-power source on the axis, ``sum / (4 pi D)``.

    The diffuse part is the fluence on the axis, not its mean over the disc; for radius 1 mm and
    depths of several mm the difference is negligible. Whether the whole launched power belongs in
    the source (it is what Farrell et al. do) is a modelling choice: only the slope matters for c_eff
    where the diffuse part dominates.

    >>> from mspsf.scene import HenyeyGreenstein
    >>> e = diffusion_axis(Medium(0.0003, 1.0, HenyeyGreenstein(0.9)), [20.0, 40.0], 184.0, 1.0)
    >>> bool(e[1] < e[0])
    True
    """
    medium = check_medium(medium)
    given = as_nonnegative_array("depth", depth, "mm")
    depths = np.atleast_1d(given).ravel()
    r = check_positive("radius", radius, "mm")
    reduced = medium.absorption + medium.scattering * (1.0 - medium.phase.mean_cosine)
    d = 1.0 / (3.0 * reduced)
    diffuse = np.array([float(diffusion_fluence(medium, 0.0, float(s), length)) for s in depths])
    total = np.exp(-medium.extinction * depths) / (math.pi * r * r) + diffuse / (4.0 * math.pi * d)
    return finish(total.reshape(given.shape))
