"""The phase function's pdf as a function of the scattering angle, without cancellation (private).

``HenyeyGreenstein.pdf(cos(theta))`` forms ``1 + g^2 - 2 g cos(theta)``, which for a peak of width
``1 - |g|`` cancels: its relative error is about ``1e-16 / (1 - |g|)^2`` (1e-10 at g = 0.999). In
terms of the angle the same quantity is a sum of positive terms::

    1 + g^2 - 2 g cos(theta) = (1 - g)^2 + 4 g sin^2(theta / 2)     (g >= 0)
                             = (1 + g)^2 + 4 |g| cos^2(theta / 2)   (g < 0)

so the model evaluates the pdf here, to full precision, for every g.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from mspsf.scene import HenyeyGreenstein, PhaseFunction


def angular_pdf(phase: PhaseFunction, theta: NDArray[np.float64]) -> NDArray[np.float64]:
    """The pdf per steradian at scattering angle ``theta`` (rad), equal to ``phase.pdf(cos(theta))``."""
    theta = np.asarray(theta, dtype=np.float64)
    if not isinstance(phase, HenyeyGreenstein):
        return phase.pdf(np.cos(theta))
    g = phase.g
    if g >= 0:
        half = np.sin(0.5 * theta)
        d = (1.0 - g) ** 2 + 4.0 * g * half * half
    else:
        half = np.cos(0.5 * theta)
        d = (1.0 + g) ** 2 - 4.0 * g * half * half
    return (1.0 - g * g) / (4.0 * np.pi * d * np.sqrt(d))
