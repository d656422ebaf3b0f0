"""Moments of a phase function: the mean square scattering angle (eq. 2) and the mean cosine."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from mspsf.model._angular import angular_pdf
from mspsf.model._quadrature import angle_rule
from mspsf.model._validation import check_phase
from mspsf.scene import Isotropic, PhaseFunction

__all__ = ["mean_cosine", "mean_square_angle"]

ISOTROPIC_MEAN_SQUARE_ANGLE = (math.pi**2 - 4.0) / 2.0
"""Eq. 2 for the isotropic phase function: (1/2) int_0^pi theta^2 sin(theta) dtheta = (pi^2 - 4) / 2."""


def mean_square_angle(phase: PhaseFunction) -> float:
    """Mean square scattering angle ``<theta^2>`` of a phase function (eq. 2), in rad^2.

    ``<theta^2> = 2 pi int_0^pi theta^2 P(theta) sin(theta) dtheta`` with ``P`` the pdf per
    steradian. This is the exact eq. 2 value, NOT the small-angle estimate ``2 (1 - g)``
    (0.2433 vs 0.2 for Henyey-Greenstein g = 0.9). Isotropic: ``(pi^2 - 4) / 2`` exactly. Otherwise
    a composite Gauss-Legendre rule graded towards the forward (or backward) peak, whose width is
    resolved down to g = 0.999 and beyond: relative error below 1e-12 for HG g in [-0.99, 0.999].
    Cached per phase function (phases are hashable).

    Parameters
    ----------
    phase : HenyeyGreenstein or Isotropic
        The single-scattering phase function.

    Returns
    -------
    float
        ``<theta^2>`` in rad^2, between 0 and pi^2.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein
    >>> round(mean_square_angle(HenyeyGreenstein(0.9)), 5)
    0.24333
    """
    return _mean_square_angle(check_phase(phase))


@lru_cache(maxsize=256)
def _mean_square_angle(phase: PhaseFunction) -> float:
    if isinstance(phase, Isotropic):
        return ISOTROPIC_MEAN_SQUARE_ANGLE
    theta, weight = angle_rule(phase)
    integrand = theta**2 * angular_pdf(phase, theta) * np.sin(theta)
    return float(2.0 * np.pi * np.dot(weight, integrand))


def mean_cosine(phase: PhaseFunction) -> float:
    """Mean cosine ``g = 2 pi int_0^pi cos(theta) P(theta) sin(theta) dtheta`` (dimensionless).

    Exact: the Henyey-Greenstein parameter ``g``, 0 for the isotropic phase function. Used by the
    diffusion coefficient (:func:`mspsf.model.diffusion_attenuation`).

    Parameters
    ----------
    phase : HenyeyGreenstein or Isotropic
        The single-scattering phase function.

    Returns
    -------
    float
        The mean cosine, in (-1, 1).

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Isotropic
    >>> mean_cosine(HenyeyGreenstein(0.9)), mean_cosine(Isotropic())
    (0.9, 0.0)
    """
    return float(check_phase(phase).mean_cosine)
