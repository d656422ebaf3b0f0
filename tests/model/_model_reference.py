"""Independent reference computations for the tests in tests/model (scipy quadrature, own formulas).

Nothing here calls mspsf.model: each quantity is recomputed from its definition, in a different
variable or form than the implementation uses (which is a fixed graded Gauss-Legendre rule in theta).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad


def hg_pdf(cos_theta: float, g: float) -> float:
    """Henyey-Greenstein pdf per steradian, written out here (not taken from mspsf.scene)."""
    d = 1.0 + g * g - 2.0 * g * cos_theta
    return (1.0 - g * g) / (4.0 * math.pi * d * math.sqrt(d))


def mean_square_angle_inverse_cdf(g: float) -> float:
    """Eq. 2 as an average over the HG inverse CDF: <theta^2> = int_0^1 theta(xi)^2 dxi.

    Uses the standard HG sampling formula cos(theta) = (1 + g^2 - q^2) / (2 g),
    q = (1 - g^2) / (1 - g + 2 g xi), and theta = 2 asin(sqrt((1 - cos theta) / 2)) with
    1 - cos(theta) = (q^2 - (1 - g)^2) / (2 g) formed without cancellation. The pdf never appears.
    """

    def integrand(xi: float) -> float:
        q = (1.0 - g * g) / (1.0 - g + 2.0 * g * xi)
        half_one_minus_mu = min(max((q * q - (1.0 - g) ** 2) / (4.0 * g), 0.0), 1.0)
        return (2.0 * math.asin(math.sqrt(half_one_minus_mu))) ** 2

    # q changes on the scale (1 -+ g) / (2 |g|) in xi next to xi = 0 (g > 0) or xi = 1 (g < 0)
    scale = (1.0 - abs(g)) / (2.0 * abs(g))
    points = [scale * k for k in (1, 10, 100, 1000) if scale * k < 1]
    if g < 0:
        points = [1.0 - p for p in points]
    value, _ = quad(integrand, 0.0, 1.0, points=points or None, epsabs=0.0, epsrel=1e-13, limit=500)
    return value


def mean_square_angle_by_parts(g: float) -> float:
    """Eq. 2 for HG after one integration by parts (d/dtheta D^-1/2 = -g sin(theta) D^-3/2):

    <theta^2> = (1 - g^2)/2 * ( -pi^2 / (g (1 + g)) + (2/g) int_0^pi theta / sqrt(D) dtheta ),
    D = 1 + g^2 - 2 g cos(theta): a milder integrand (D^-1/2 instead of D^-3/2).
    """
    width = -math.log(abs(g))
    points = [width * k for k in (0.25, 1, 4, 16, 64) if width * k < math.pi]
    if g < 0:
        points = [math.pi - p for p in points]
    integral, _ = quad(
        lambda t: t / math.sqrt(1.0 + g * g - 2.0 * g * math.cos(t)),
        0.0,
        math.pi,
        points=points or None,
        epsabs=0.0,
        epsrel=1e-13,
        limit=500,
    )
    return (1.0 - g * g) / 2.0 * (-(math.pi**2) / (g * (1.0 + g)) + 2.0 / g * integral)


def angle_points(g: float, stretch: float = 1.0, upper: float = math.pi) -> list[float] | None:
    """Breakpoints for quad near the HG peak (forward for g > 0, backward at ``upper`` for g < 0)."""
    if g == 0:
        return None
    width = -math.log(abs(g)) * stretch
    points = [width * k for k in (0.25, 1, 4, 16, 64) if width * k < upper]
    if g < 0:
        points = [upper - p for p in points]
    return points or None


def ms_norm_reference(ell: float, g: float) -> float:
    """N(ell) in the variable phi = theta / sqrt(n).

    N = 2 pi sqrt(n) int_0^(pi / sqrt n) P(phi) sin(sqrt(n) phi) dphi, with P written out (hg_pdf).
    """
    n = ell / -math.expm1(-ell) if ell > 0 else 1.0
    root = math.sqrt(n)
    upper = math.pi / root
    value, _ = quad(
        lambda phi: hg_pdf(math.cos(phi), g) * math.sin(root * phi),
        0.0,
        upper,
        points=angle_points(g, 1.0, upper),
        epsabs=0.0,
        epsrel=1e-11,
        limit=500,
    )
    return 2.0 * math.pi * root * value


def sphere_integral(f, g: float, stretch: float = 1.0) -> float:
    """2 pi int_0^pi f(theta) sin(theta) dtheta with breakpoints for a peak of stretched width."""
    value, _ = quad(
        lambda t: f(t) * math.sin(t),
        0.0,
        math.pi,
        points=angle_points(g, stretch),
        epsabs=1e-15,
        epsrel=1e-12,
        limit=500,
    )
    return 2.0 * math.pi * value


def eq1_raw(S: np.ndarray, a: float, b: float, theta2: float) -> np.ndarray:
    """Eq. 1 in the paper's first form, w^2 = 1/2 (16 alpha / (b S^3) + 2 a / (3 S))^-1.

    With alpha = 1 / (2 theta2) (the paper's section 3.2); needs S, b > 0.
    """
    alpha = 1.0 / (2.0 * theta2)
    S = np.asarray(S, dtype=np.float64)
    return 0.5 / (16.0 * alpha / (b * S**3) + 2.0 * a / (3.0 * S))
