"""Lateral spread of a collimated beam: eq. 1 (mm^2), eq. 18 (mean free paths^2) and the FWHM.

Eq. 1 of the paper (section 3.2, "Spreading Width"; docs/model.md) gives the variance ``w^2`` of the Gaussian
cross-section in one lateral coordinate after a path of length ``S``::

    w^2 = correction * b <theta^2> S^3 / (16 (1 + S^2 / (12 l^2))),    l^2 = 1 / (a b <theta^2>)

``correction = 1`` is the paper's raw eq. 1; the default 2/3 is the paper's correction that makes
both limits equal Tessendorf's path-integral results. The denominator is evaluated as
``16 + (4/3) a y`` with ``y = b <theta^2> S^2``, so ``a = 0`` (``l`` infinite) needs no special case.

``form="tanh"`` is the alternative with the same two limits (not what the paper prints)::

    w^2 = correction * (3 / (2 a)) (S/2 - l tanh(S / (2 l)))
        = correction * (3/16) b <theta^2> S^3 phi(z),   z = S / (2 l),   phi(z) = (z - tanh z) / z^3

Expanding ``z - tanh z = z^3/3 - 2 z^5/15 + ...`` gives ``phi(0) = 1/3``, i.e. the short limit
``b <theta^2> S^3 / 16`` of eq. 1; for ``z -> inf`` it tends to ``3 S / (4 a)``, eq. 1's long limit.
For ``z < 2`` ``phi`` is evaluated from the cancellation-free series
``z cosh z - sinh z = sum_{k>=1} 2k z^(2k+1) / (2k+1)!`` divided by ``z^3 cosh z``; this also covers
``a = 0``. The two forms differ by at most 11 % (near ``S / l = 7``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.model._validation import as_nonnegative_array, check_form, check_medium, finish
from mspsf.model.phase_moments import mean_square_angle
from mspsf.scene import Medium, check_finite_nonnegative, check_positive

__all__ = [
    "FWHM_FACTOR",
    "spread_fwhm",
    "spread_fwhm_coefficients",
    "spread_variance",
    "spread_variance_coefficients",
    "spread_variance_optical",
    "spread_variance_optical_coefficients",
]

FWHM_FACTOR = 2.0 * math.sqrt(2.0 * math.log(2.0))
"""FWHM of a Gaussian in units of its standard deviation, 2 sqrt(2 ln 2) = 2.35482."""

DEFAULT_CORRECTION = 2.0 / 3.0
"""The paper's correction factor of eq. 1 (section 3.2)."""

_TANH_SERIES_LIMIT = 2.0  # below this z = S / (2 l) the tanh form uses the series for phi(z)
_TANH_SERIES_TERMS = 14  # 2k / (2k + 1)! for k = 1..14: truncation < 1e-20 relative at z = 2
# coefficients of phi(z) cosh(z) as a polynomial in z^2, highest power first (for np.polyval)
_TANH_SERIES = np.array(
    [2.0 * k / math.factorial(2 * k + 1) for k in range(_TANH_SERIES_TERMS, 0, -1)], dtype=np.float64
)


def _check_correction(correction: Any) -> float:
    return check_positive("correction", correction)


def _tanh_form(
    S: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64], theta2: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(3 / (2 a)) (S/2 - l tanh(S / (2 l)))`` without the correction, stable for every input."""
    abt = a * b * theta2
    z = 0.5 * S * np.sqrt(abt)
    out = np.empty_like(z)
    small = z < _TANH_SERIES_LIMIT
    zs = z[small]
    phi = np.polyval(_TANH_SERIES, zs * zs) / np.cosh(zs)
    Ss = S[small]
    out[small] = (3.0 / 16.0) * b[small] * theta2[small] * Ss * Ss * Ss * phi
    large = ~small  # here z >= 2, so a, b, theta2 > 0 and l is finite
    length = 1.0 / np.sqrt(abt[large])
    out[large] = (1.5 / a[large]) * (0.5 * S[large] - length * np.tanh(z[large]))
    return out


def spread_variance_coefficients(
    S: ArrayLike,
    absorption: ArrayLike,
    scattering: ArrayLike,
    theta2: ArrayLike,
    correction: float = DEFAULT_CORRECTION,
    form: str = "paper",
) -> NDArray[np.float64]:
    """Beam variance ``w^2`` (eq. 1) from coefficient arrays, in mm^2; broadcasts all arrays.

    The array core behind :func:`spread_variance`, for sweeps over the coefficients:
    ``w^2 = correction * b theta2 S^3 / (16 (1 + S^2 a b theta2 / 12))`` (``form="paper"``), or the
    tanh form with the same limits (``form="tanh"``, see the module docstring).

    Parameters
    ----------
    S : array_like
        Path length in mm, finite and >= 0.
    absorption, scattering : array_like
        Absorption ``a`` and scattering ``b`` coefficients in 1/mm, finite and >= 0.
    theta2 : array_like
        Mean square scattering angle ``<theta^2>`` (eq. 2) in rad^2, finite and >= 0.
    correction : float
        Factor on eq. 1, > 0; 2/3 (default) is the paper's correction, 1 the raw eq. 1.
    form : {"paper", "tanh"}
        Which closed form.

    Returns
    -------
    ndarray of float64
        ``w^2`` in mm^2 (a numpy scalar for scalar inputs), finite and >= 0.

    Examples
    --------
    >>> float(spread_variance_coefficients(10.0, 0.0, 0.5, 0.2, correction=1.0))  # 0.5*0.2*1000/16
    6.25
    >>> spread_variance_coefficients([10.0, 100.0], 0.01, 0.5, 0.2).round(3)  # correction 2/3
    array([   4.132, 2272.727])
    """
    S = as_nonnegative_array("S", S, "mm")
    a = as_nonnegative_array("absorption", absorption, "1/mm")
    b = as_nonnegative_array("scattering", scattering, "1/mm")
    t2 = as_nonnegative_array("theta2", theta2, "rad^2")
    correction = _check_correction(correction)
    form = check_form(form)
    S, a, b, t2 = np.broadcast_arrays(S, a, b, t2)
    if form == "paper":
        y = b * t2 * S * S  # mm; S^2 / (12 l^2) = a y / 12
        w2 = S * y / (16.0 + (4.0 / 3.0) * a * y)
    else:
        w2 = _tanh_form(S, a, b, t2)
    return finish(correction * w2)


def spread_variance(
    S: ArrayLike, medium: Medium, correction: float = DEFAULT_CORRECTION, form: str = "paper"
) -> NDArray[np.float64]:
    """Variance ``w^2`` of the beam cross-section after a path of ``S`` mm (eq. 1), in mm^2.

    ``w^2 = correction * b <theta^2> S^3 / (16 (1 + S^2 / (12 l^2)))`` with
    ``l^2 = 1 / (a b <theta^2>)`` and ``<theta^2>`` from eq. 2 (:func:`mean_square_angle`). ``w`` is
    the standard deviation in ONE lateral coordinate. ``a = 0`` gives the no-absorption limit
    ``correction * b <theta^2> S^3 / 16``; ``b = 0`` gives 0.

    Parameters
    ----------
    S : array_like
        Path length in mm, finite and >= 0.
    medium : Medium
        Coefficients (1/mm) and phase function.
    correction : float
        Factor on eq. 1, > 0; 2/3 (default) is the paper's correction, 1 the raw eq. 1.
    form : {"paper", "tanh"}
        ``"paper"`` is eq. 1; ``"tanh"`` is ``correction (3/(2a)) (S/2 - l tanh(S/(2l)))``, same limits.

    Returns
    -------
    ndarray of float64
        ``w^2`` in mm^2, shaped like ``S``.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Medium
    >>> m = Medium(absorption=0.0003, scattering=0.4611, phase=HenyeyGreenstein(0.9))
    >>> round(float(spread_variance(100.0, m)), 2)  # mm^2
    4547.34
    """
    medium = check_medium(medium)
    return spread_variance_coefficients(
        S, medium.absorption, medium.scattering, mean_square_angle(medium.phase), correction, form
    )


def spread_variance_optical_coefficients(
    ell: ArrayLike,
    absorption: ArrayLike,
    scattering: ArrayLike,
    theta2: ArrayLike,
    correction: float = DEFAULT_CORRECTION,
) -> NDArray[np.float64]:
    """Beam variance in optical units (eq. 18) from coefficient arrays, in mean free paths^2.

    ``w_opt^2 = correction * theta2 ell^3 / (16 (1 + theta2 (a/b) ell^2 / 12))``, i.e.
    ``b^2 * w^2(ell / b)`` of :func:`spread_variance_coefficients`; with the default correction 2/3
    it is the paper's eq. 18 (section 4.5), ``theta2 ell^3 / (24 (1 + theta2 (a/b) ell^2 / 12))``.
    At ``b = 0`` the ratio ``a/b`` is infinite for ``a > 0`` and the result is its limit, 0 (no
    scattering, no spread); ``a = 0`` (also with ``b = 0``) gives the no-absorption value
    ``correction * theta2 ell^3 / 16``.

    Parameters
    ----------
    ell : array_like
        Optical path (number of scattering events, ``b S``), dimensionless, finite and >= 0.
    absorption, scattering : array_like
        ``a`` and ``b`` in 1/mm (only their ratio matters), finite and >= 0.
    theta2 : array_like
        ``<theta^2>`` (eq. 2) in rad^2, finite and >= 0.
    correction : float
        Factor on eq. 1, > 0 (default 2/3).

    Returns
    -------
    ndarray of float64
        ``w_opt^2`` in mean free paths squared; the physical width is ``w_opt / b``.

    Examples
    --------
    >>> float(spread_variance_optical_coefficients(6.0, 0.0, 0.5, 0.25))  # 0.25 * 216 / 24
    2.25
    """
    ell = as_nonnegative_array("ell", ell)
    a = as_nonnegative_array("absorption", absorption, "1/mm")
    b = as_nonnegative_array("scattering", scattering, "1/mm")
    t2 = as_nonnegative_array("theta2", theta2, "rad^2")
    correction = _check_correction(correction)
    ell, a, b, t2 = np.broadcast_arrays(ell, a, b, t2)
    y = t2 * ell * ell
    numerator = y * b
    denominator = 16.0 * b + (4.0 / 3.0) * a * y  # 16 b (1 + y (a/b) / 12)
    # denominator = 0 only where b = 0 and (a = 0 or y = 0): the no-absorption value applies
    ratio = np.divide(y, 16.0, out=np.empty_like(y))
    np.divide(numerator, denominator, out=ratio, where=denominator > 0)
    return finish(correction * ell * ratio)


def spread_variance_optical(
    ell: ArrayLike, medium: Medium, correction: float = DEFAULT_CORRECTION
) -> NDArray[np.float64]:
    """Beam variance after ``ell`` mean free paths (eq. 18), in mean free paths squared.

    ``w_opt^2 = correction * <theta^2> ell^3 / (16 (1 + <theta^2> (a/b) ell^2 / 12))``; with the
    default correction 2/3 this is the paper's eq. 18 (section 4.5), ``<theta^2> ell^3 / (24 (1 + ...))``. It
    equals ``b^2 * spread_variance(ell / b, medium, correction)``; the renderer uses it with
    ``ell = int b ds``. ``b = 0``: 0 if ``a > 0``, the no-absorption value if ``a = 0`` (see
    :func:`spread_variance_optical_coefficients`).

    Parameters
    ----------
    ell : array_like
        Optical path, dimensionless, finite and >= 0.
    medium : Medium
        Coefficients (1/mm) and phase function.
    correction : float
        Factor on eq. 1, > 0 (default 2/3).

    Returns
    -------
    ndarray of float64
        ``w_opt^2`` in mean free paths squared, shaped like ``ell``.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Medium
    >>> m = Medium(absorption=0.0003, scattering=0.4611, phase=HenyeyGreenstein(0.9))
    >>> round(float(spread_variance_optical(46.11, m)), 2)  # = 0.4611**2 * spread_variance(100, m)
    966.83
    """
    medium = check_medium(medium)
    return spread_variance_optical_coefficients(
        ell, medium.absorption, medium.scattering, mean_square_angle(medium.phase), correction
    )


def spread_fwhm_coefficients(
    S: ArrayLike,
    absorption: ArrayLike,
    scattering: ArrayLike,
    theta2: ArrayLike,
    shift: float = 8.0,
    correction: float = DEFAULT_CORRECTION,
    form: str = "paper",
) -> NDArray[np.float64]:
    """FWHM of the beam with the paper's shift (section 3.3), from coefficient arrays, in mm.

    ``FWHM = 2 sqrt(2 ln 2) w(S - shift / b)`` with ``w^2`` from
    :func:`spread_variance_coefficients`, and 0 where ``S - shift / b <= 0`` or ``b = 0``.

    Parameters
    ----------
    S : array_like
        Distance from the entry point in mm, finite and >= 0.
    absorption, scattering : array_like
        ``a`` and ``b`` in 1/mm, finite and >= 0.
    theta2 : array_like
        ``<theta^2>`` (eq. 2) in rad^2, finite and >= 0.
    shift : float
        The shift in mean free paths, finite and >= 0; the paper uses 8.
    correction : float
        Factor on eq. 1, > 0 (default 2/3).
    form : {"paper", "tanh"}
        Which closed form of ``w^2``.

    Returns
    -------
    ndarray of float64
        FWHM in mm.

    Examples
    --------
    >>> spread_fwhm_coefficients([10.0, 26.0], 0.0, 0.5, 0.2, correction=1.0).round(4)  # 16 mm shift
    array([0.    , 5.8871])
    """
    shift = check_finite_nonnegative("shift", shift, "mean free paths")
    S = as_nonnegative_array("S", S, "mm")
    b = as_nonnegative_array("scattering", scattering, "1/mm")
    S, b = np.broadcast_arrays(S, b)
    shifted = np.zeros_like(S)
    started = (b > 0) & (S * b > shift)  # S > shift / b without dividing by a tiny b
    shifted[started] = S[started] - shift / b[started]
    w2 = spread_variance_coefficients(shifted, absorption, b, theta2, correction, form)
    return finish(FWHM_FACTOR * np.sqrt(w2))


def spread_fwhm(
    S: ArrayLike,
    medium: Medium,
    shift: float = 8.0,
    correction: float = DEFAULT_CORRECTION,
    form: str = "paper",
) -> NDArray[np.float64]:
    """Full width at half maximum of the beam cross-section at ``S`` mm, with the 8/b shift, in mm.

    Section 3.3 / Fig. 4: ``FWHM = 2 sqrt(2 ln 2) w = 2.35482 w`` with ``w^2`` from eq. 1
    (:func:`spread_variance`) evaluated at the shifted length ``S - shift / b`` (blurring starts
    after ``shift`` mean free paths), and 0 where ``S - shift / b <= 0``. ``b = 0``: 0 everywhere.

    Parameters
    ----------
    S : array_like
        Distance from the entry point in mm, finite and >= 0.
    medium : Medium
        Coefficients (1/mm) and phase function.
    shift : float
        The shift in mean free paths, finite and >= 0 (default 8, the paper's).
    correction : float
        Factor on eq. 1, > 0 (default 2/3).
    form : {"paper", "tanh"}
        Which closed form of ``w^2``.

    Returns
    -------
    ndarray of float64
        FWHM in mm, shaped like ``S``.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Medium
    >>> m = Medium(absorption=0.0003, scattering=0.4611, phase=HenyeyGreenstein(0.9))
    >>> spread_fwhm([10.0, 100.0], m).round(2)  # mm; zero before 8 / b = 17.35 mm
    array([  0.  , 119.84])
    """
    medium = check_medium(medium)
    return spread_fwhm_coefficients(
        S, medium.absorption, medium.scattering, mean_square_angle(medium.phase), shift, correction, form
    )
