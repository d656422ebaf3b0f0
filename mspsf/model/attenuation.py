"""Attenuation along the beam axis (section 3.3, Fig. 5): Beer-Lambert, effective, diffusion."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.model._validation import as_nonnegative_array, check_medium, finish
from mspsf.model.phase_moments import mean_cosine
from mspsf.scene import Medium, check_finite_nonnegative

__all__ = ["beer_lambert", "diffusion_attenuation", "effective_attenuation"]


def beer_lambert(S: ArrayLike, medium: Medium) -> NDArray[np.float64]:
    """Transmittance of the unscattered beam, ``exp(-c S)`` with ``c = a + b`` (Fig. 5), dimensionless.

    Parameters
    ----------
    S : array_like
        Path length in mm, finite and >= 0.
    medium : Medium
        Coefficients in 1/mm.

    Returns
    -------
    ndarray of float64
        ``exp(-c S)`` in [0, 1].

    Examples
    --------
    >>> from mspsf.scene import Medium
    >>> round(float(beer_lambert(10.0, Medium(0.0003, 0.4611))), 6)  # exp(-4.614)
    0.009912
    """
    return effective_attenuation(S, medium, 1.0)


def effective_attenuation(S: ArrayLike, medium: Medium, factor: float) -> NDArray[np.float64]:
    """Beer-Lambert-like decay with an effective coefficient, ``exp(-factor c S)``, dimensionless.

    Fig. 5: the Monte Carlo axial signal decays like ``exp(-c_eff s)`` with ``c_eff`` down to about
    0.45 c for the densest medium (c = 0.4614 /mm); ``factor = 1`` is :func:`beer_lambert`.

    Parameters
    ----------
    S : array_like
        Path length in mm, finite and >= 0.
    medium : Medium
        Coefficients in 1/mm.
    factor : float
        ``c_eff / c``, finite and >= 0.

    Returns
    -------
    ndarray of float64
        ``exp(-factor c S)`` in [0, 1].

    Examples
    --------
    >>> from mspsf.scene import Medium
    >>> round(float(effective_attenuation(10.0, Medium(0.0003, 0.4611), 0.45)), 6)  # exp(-2.0763)
    0.125393
    """
    S = as_nonnegative_array("S", S, "mm")
    factor = check_finite_nonnegative("factor", factor)
    c = check_medium(medium).extinction
    return finish(np.exp(-(factor * c) * S))


def diffusion_attenuation(medium: Medium) -> float:
    """Diffusion-theory attenuation coefficient ``sqrt(3 a (a + b (1 - g)))`` in 1/mm (Fig. 5).

    The effective transport coefficient of the diffusion approximation, with ``g`` the mean cosine
    (:func:`mean_cosine`) and ``b (1 - g)`` the reduced scattering coefficient; the paper notes that
    it predicts the axial decay worse than ``0.45 c``. 0 without absorption.

    Parameters
    ----------
    medium : Medium
        Coefficients in 1/mm and phase function.

    Returns
    -------
    float
        The coefficient in 1/mm.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Medium
    >>> round(diffusion_attenuation(Medium(0.0003, 0.4611, HenyeyGreenstein(0.9))), 6)
    0.006463
    """
    medium = check_medium(medium)
    a, b = medium.absorption, medium.scattering
    return math.sqrt(3.0 * a * (a + b * (1.0 - mean_cosine(medium.phase))))
