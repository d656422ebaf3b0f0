"""The limits of the beam variance (the paper's eq. 1, section 3.2, and Tessendorf's path-integral
results; docs/model.md), in mm^2.

With ``l^2 = 1 / (a b <theta^2>)`` (the diffusive path length) and ``<theta^2>`` from eq. 2:

============================  ==========================================================
``paper_short_limit``         eq. 1 without absorption (S << l): ``b <theta^2> S^3 / 16``
``paper_long_limit``          eq. 1 for S >> l: ``(3/4) <theta^2> b S l^2 = 3 S / (4 a)``
``tessendorf_short_limit``    path integral, no absorption: ``b <theta^2> S^3 / 24``
``tessendorf_long_limit``     path integral, long paths: ``b <theta^2> S l^2 / 2 = S / (2 a)``
============================  ==========================================================

The paper's limits are 3/2 times Tessendorf's, hence the 2/3 correction. The long limits are
infinite for ``a = 0`` (``l`` infinite: the beam never reaches the diffusive regime) and ``S > 0``;
that is the mathematically right value and what these functions return (0 at ``S = 0``). They do
not depend on ``b``. :func:`mspsf.model.spread_variance` itself is always finite.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.model._validation import as_nonnegative_array, check_medium, finish
from mspsf.model.phase_moments import mean_square_angle
from mspsf.scene import Medium

__all__ = ["paper_long_limit", "paper_short_limit", "tessendorf_long_limit", "tessendorf_short_limit"]


def _short(S: ArrayLike, medium: Medium, denominator: float) -> NDArray[np.float64]:
    S = as_nonnegative_array("S", S, "mm")
    medium = check_medium(medium)
    return finish(medium.scattering * mean_square_angle(medium.phase) * S**3 / denominator)


def _long(S: ArrayLike, medium: Medium, factor: float) -> NDArray[np.float64]:
    S = as_nonnegative_array("S", S, "mm")
    a = check_medium(medium).absorption
    if a > 0:
        return finish(factor * S / a)
    return finish(np.where(S > 0, np.inf, 0.0))


def paper_short_limit(S: ArrayLike, medium: Medium) -> NDArray[np.float64]:
    """Eq. 1 without absorption, ``w^2 = b <theta^2> S^3 / 16``, in mm^2 (S in mm).

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Medium
    >>> m = Medium(0.0, 0.5, HenyeyGreenstein(0.9))
    >>> round(float(paper_short_limit(2.0, m)), 6)  # 0.5 * 0.2433256 * 8 / 16
    0.060831
    """
    return _short(S, medium, 16.0)


def paper_long_limit(S: ArrayLike, medium: Medium) -> NDArray[np.float64]:
    """Eq. 1 for ``S >> l``, ``w^2 = (3/4) <theta^2> b S l^2 = 3 S / (4 a)``, in mm^2 (S in mm).

    Infinite for ``a = 0`` and ``S > 0``.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Medium
    >>> float(paper_long_limit(100.0, Medium(0.01, 0.5, HenyeyGreenstein(0.9))))  # 300 / 0.04
    7500.0
    """
    return _long(S, medium, 0.75)


def tessendorf_short_limit(S: ArrayLike, medium: Medium) -> NDArray[np.float64]:
    """Tessendorf's no-absorption result ``w^2 = b <theta^2> S^3 / 24``, in mm^2 (S in mm).

    Equals (2/3) :func:`paper_short_limit`.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Medium
    >>> m = Medium(0.0, 0.5, HenyeyGreenstein(0.9))
    >>> round(float(tessendorf_short_limit(2.0, m)), 6)  # 0.5 * 0.2433256 * 8 / 24
    0.040554
    """
    return _short(S, medium, 24.0)


def tessendorf_long_limit(S: ArrayLike, medium: Medium) -> NDArray[np.float64]:
    """Tessendorf's long-path result ``w^2 = b <theta^2> S l^2 / 2 = S / (2 a)``, in mm^2 (S in mm).

    Equals (2/3) :func:`paper_long_limit`; infinite for ``a = 0`` and ``S > 0``.

    Examples
    --------
    >>> from mspsf.scene import HenyeyGreenstein, Medium
    >>> float(tessendorf_long_limit(100.0, Medium(0.01, 0.5, HenyeyGreenstein(0.9))))  # 100 / 0.02
    5000.0
    """
    return _long(S, medium, 0.5)
