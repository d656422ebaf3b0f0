"""The multiple-scattering phase function of Tessendorf & Wasson (1994), used in Algorithm 2 step 4.

After ``ell`` mean free paths the angular distribution is the single-scattering phase function
stretched by ``sqrt(n)``::

    P_MS(ell, theta) = P(theta / sqrt(n)) / N(ell),     n = ell / (1 - exp(-ell))
    N(ell) = 2 pi int_0^pi P(theta / sqrt(n)) sin(theta) dtheta

so that ``P_MS`` integrates to 1 over the sphere. ``n -> 1`` as ``ell -> 0`` (evaluated with
``expm1``) and ``n -> ell`` for large ``ell``. ``P(theta)`` means ``phase.pdf(cos(theta))`` (evaluated in a
cancellation-free form of the angle, see ``mspsf.model._angular``).

``N`` is computed with a fixed composite Gauss-Legendre rule in ``theta`` graded towards the phase
function's peak (160 nodes for HG g = 0.999, 100 for g = 0.9; see ``mspsf.model._quadrature``):
every ``ell`` costs that many pdf evaluations, vectorised, and the relative error is below 1e-12
for all ``ell >= 0`` and HG g in [-0.99, 0.999].
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.model._angular import angular_pdf
from mspsf.model._quadrature import angle_rule
from mspsf.model._validation import as_angle_array, as_nonnegative_array, check_phase, finish
from mspsf.scene import PhaseFunction

__all__ = ["ms_phase", "ms_phase_norm", "ms_scattering_order"]

_CHUNK = 4096  # ell values per vectorised block (bounds the temporary to _CHUNK x nodes)


def _order(ell: NDArray[np.float64]) -> NDArray[np.float64]:
    n = np.ones_like(ell)
    positive = ell > 0
    with np.errstate(under="ignore"):
        n[positive] = ell[positive] / -np.expm1(-ell[positive])
    return n


def ms_scattering_order(ell: ArrayLike) -> NDArray[np.float64]:
    """Effective number of scattering events ``n = ell / (1 - exp(-ell))``, dimensionless.

    Parameters
    ----------
    ell : array_like
        Optical path (mean free paths), finite and >= 0.

    Returns
    -------
    ndarray of float64
        ``n >= 1``; exactly 1 at ``ell = 0``.

    Examples
    --------
    >>> ms_scattering_order([0.0, 1.0]).round(6)  # 1 / (1 - 1/e) = 1.581977
    array([1.      , 1.581977])
    """
    return finish(_order(as_nonnegative_array("ell", ell)))


def _norm(ell: NDArray[np.float64], phase: PhaseFunction) -> NDArray[np.float64]:
    theta, weight = angle_rule(phase)
    sin_weight = 2.0 * np.pi * weight * np.sin(theta)
    scale = 1.0 / np.sqrt(_order(ell.ravel()))
    out = np.empty_like(scale)
    for start in range(0, scale.size, _CHUNK):
        s = scale[start : start + _CHUNK, None]
        out[start : start + _CHUNK] = angular_pdf(phase, s * theta) @ sin_weight
    return out.reshape(ell.shape)


def ms_phase_norm(ell: ArrayLike, phase: PhaseFunction) -> NDArray[np.float64]:
    """Normalisation ``N(ell) = 2 pi int_0^pi P(theta / sqrt(n)) sin(theta) dtheta``, dimensionless.

    Parameters
    ----------
    ell : array_like
        Optical path (mean free paths), finite and >= 0.
    phase : HenyeyGreenstein or Isotropic
        The single-scattering phase function.

    Returns
    -------
    ndarray of float64
        ``N(ell)``, shaped like ``ell``; 1 at ``ell = 0`` and for the isotropic phase function.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein
    >>> ms_phase_norm([1.0, 100.0], HenyeyGreenstein(0.9)).round(4)  # quadrature (tests): 1.5390, 49.471
    array([ 1.539 , 49.4709])
    """
    ell = as_nonnegative_array("ell", ell)
    return finish(_norm(ell, check_phase(phase)))


def ms_phase(ell: ArrayLike, theta: ArrayLike, phase: PhaseFunction) -> NDArray[np.float64]:
    """Multiple-scattering phase function ``P_MS(ell, theta) = P(theta / sqrt(n)) / N(ell)``, per sr.

    Broadcasts ``ell`` against ``theta``; ``N`` is computed once per entry of ``ell``.

    Parameters
    ----------
    ell : array_like
        Optical path (mean free paths), finite and >= 0.
    theta : array_like
        Angle to the light direction in rad, 0 <= theta <= pi.
    phase : HenyeyGreenstein or Isotropic
        The single-scattering phase function.

    Returns
    -------
    ndarray of float64
        ``P_MS`` per steradian; equals ``phase.pdf(cos(theta))`` at ``ell = 0``.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein
    >>> hg = HenyeyGreenstein(0.9)
    >>> round(float(ms_phase(0.0, 0.0, hg)), 4), round(float(ms_phase(10.0, 0.0, hg)), 4)
    (15.1197, 1.8297)
    """
    ell = as_nonnegative_array("ell", ell)
    theta = as_angle_array("theta", theta)
    phase = check_phase(phase)
    scale = 1.0 / np.sqrt(_order(ell))
    return finish(angular_pdf(phase, theta * scale) / _norm(ell, phase))
