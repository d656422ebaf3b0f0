"""Width model of the tank's beam from the transport solution (issue 25): rms radii in (b, g, x).

For a pencil beam entering the tank's slab (absorption 0.0003 /mm, length 184 mm, HG phase function,
the 5 degree direction filter) the model gives the rms radius (mm) of two radial profiles at distance x
from the entry face, as the Monte Carlo measures it (:func:`mspsf.validate.radial.second_moment_radius`
of the 12 mm window-averaged profile on 1 mm annuli to 500 mm, first collisions / the uncollided beam
left out):

* ``fluence_rms`` (scattered fluence): a closed form, a response surface in the logarithm of the
  width over the distance,

      ln(W / x) = sum_{i + j + l <= 5} c_ijl P_i(t) P_j(v) P_l(s),

  with Legendre polynomials ``P`` of ``t = log10(b / 0.1 mm^-1)``,
  ``v = ln((1 - g) / sqrt(0.025)) / ln(sqrt(10))`` and ``s = ln(x / sqrt(5400 mm^2)) / ln(sqrt(6))``;
* ``events_rms`` (direction-filtered event density, the paper's estimator): no low-degree surface
  holds it within 5 % (it turns from the cone's once-scattered core, rms / x ~ 0.04, to the diffuse
  halo, rms / x ~ 1-2, over a factor of about 2 in b (1 - g) x), so it is the transport solution's
  table on the fit grid (:data:`EVENTS_TABLE`), interpolated monotonically (PCHIP) in
  (ln b, ln(1 - g), ln x).

Domain: b 0.01-1 /mm, g 0.5-0.95, x 30-180 mm (:data:`DOMAIN`; outside it the model raises). Both were
fitted to the transport solution (:mod:`mspsf.model.transport`, revision 3; 3 polar nodes per panel up
to g = 0.9, the forward peak's 8 at g = 0.95) on a grid of 42 media and checked on two draws of 110
held-out media drawn at random (``studies/width_model_fit.py``; the errors are in docs/transport.md).
They hold only for the tank's absorption, length and filter. The core FWHMs are not surfaces or tables
of widths (neither holds them within 5 %): their model applies the statistic to a modelled profile
(:mod:`mspsf.model.core_profile`, :mod:`mspsf.validate.core_width`).
Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

import math
from itertools import product

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import RegularGridInterpolator

__all__ = [
    "DOMAIN",
    "EVENTS_TABLE",
    "FLUENCE_COEFFICIENTS",
    "QUANTITIES",
    "TABLE_B",
    "TABLE_DISTANCES",
    "TABLE_G",
    "design_matrix",
    "fit_coefficients",
    "width_model",
]

QUANTITIES = ("fluence_rms", "events_rms")
DOMAIN = {"scattering": (0.01, 1.0), "g": (0.5, 0.95), "distance": (30.0, 180.0)}
"""The model's domain: b (1/mm), HG g, x (mm)."""
DEGREE = 5
"""Total degree of the fluence's response surface (56 coefficients)."""
TABLE_B = tuple(float(b) for b in np.geomspace(0.01, 1.0, 7))
TABLE_G = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95)
TABLE_DISTANCES = (30.0, 60.0, 90.0, 120.0, 150.0, 180.0)


def _exponents(degree: int) -> list[tuple[int, int, int]]:
    """(i, j, l) with i + j + l <= degree, in a fixed order."""
    return [e for e in product(range(degree + 1), repeat=3) if sum(e) <= degree]


def _checked(scattering: ArrayLike, g: ArrayLike, distance: ArrayLike) -> list[NDArray[np.float64]]:
    """The three arguments broadcast to one shape; ValueError outside :data:`DOMAIN`."""
    values = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (scattering, g, distance)))
    for (name, (low, high)), value in zip(DOMAIN.items(), values, strict=True):
        inside = np.isfinite(value) & (value >= low * (1 - 1e-12)) & (value <= high * (1 + 1e-12))
        if not np.all(inside):
            raise ValueError(f"{name} = {value!r} is outside the width model's domain [{low}, {high}]")
    return values


def design_matrix(
    scattering: ArrayLike, g: ArrayLike, distance: ArrayLike, degree: int = DEGREE
) -> NDArray[np.float64]:
    """The basis ``P_i(t) P_j(v) P_l(s)`` at each point (module docstring), shape (..., n_coefficients)."""
    b, gg, x = _checked(scattering, g, distance)
    t = np.log10(b / 0.1)
    v = np.log((1.0 - gg) / math.sqrt(0.025)) / math.log(math.sqrt(10.0))
    s = np.log(x / math.sqrt(5400.0)) / math.log(math.sqrt(6.0))
    leg = [np.polynomial.legendre.legvander(u, degree).reshape(*b.shape, degree + 1) for u in (t, v, s)]
    return np.stack(
        [leg[0][..., i] * leg[1][..., j] * leg[2][..., n] for i, j, n in _exponents(degree)], axis=-1
    )


def fit_coefficients(
    scattering: ArrayLike, g: ArrayLike, distance: ArrayLike, target: ArrayLike, degree: int = DEGREE
) -> NDArray[np.float64]:
    """Least-squares coefficients of ``target`` (e.g. ln(W / x); finite values used) on the basis."""
    y = np.asarray(target, dtype=np.float64)
    a = design_matrix(scattering, g, distance, degree)
    keep = np.isfinite(y)
    if keep.sum() < a.shape[-1]:
        raise ValueError(f"{int(keep.sum())} finite values cannot fit {a.shape[-1]} coefficients")
    return np.linalg.lstsq(a[keep], y[keep], rcond=None)[0]


# fmt: off
FLUENCE_COEFFICIENTS: tuple[float, ...] = (
    0.58227299, -0.70286801, 0.0047367588, -0.014846252, -8.5491162e-05, -0.0067442138, -0.026957447,
    0.066573415, -0.021289024, -0.0029352584, 0.0019329558, -0.057035871, 0.0066587699, 0.0019249156,
    0.00034387351, 0.0047348233, -0.0011542597, 0.00057015139, 0.00086248171, -0.00040441909, -5.3853403e-05,
    -0.14711376, 0.19708333, -0.050972357, -0.0088523441, 0.0020449853, -0.29417465, 0.0018444993,
    0.007598132, 0.00032268322, 0.078751567, -0.015691246, 0.0015398634, 0.0030863323, 0.00036668012,
    -0.0023790509, -0.14282395, -0.044675825, -0.00094117484, 0.004664143, 0.14774279, -0.016125965,
    0.0050070106, -0.00026772608, 0.0057981653, -0.015474256, 0.021910827, -0.00048120712, 0.011553648,
    0.011428867, 0.00030849819, -0.038804501, 0.014749253, 0.0090396279, -0.038095134, -0.0060007415,
)
# fmt: on
"""The fluence's ``c_ijl`` in the order of ``_exponents(5)`` (``studies/width_model_fit.py`` prints them)."""

# fmt: off
EVENTS_TABLE: tuple[float, ...] = (
    46.2847, 55.9504, 65.5641, 75.185, 84.5276, 92.6802, 30.2874, 37.6134, 45.3664, 53.6097, 62.1023, 69.9914,
    17.0433, 21.6669, 26.9055, 32.8556, 39.3897, 45.8789, 7.52156, 9.83249, 12.6584, 16.0806, 20.0653,
    24.2747, 2.27487, 3.3526, 4.70055, 6.31269, 8.17507, 10.1615, 1.25472, 2.11805, 3.12059, 4.24208, 5.46725,
    6.71737, 54.8759, 72.6012, 90.0236, 106.624, 121.709, 133.712, 39.4789, 54.8167, 71.2401, 88.1349,
    104.565, 118.508, 24.537, 35.5399, 48.5217, 63.2474, 78.9965, 93.6696, 11.9118, 17.8053, 25.4363, 35.0117,
    46.4159, 58.3392, 3.53836, 5.51017, 8.22409, 11.8547, 16.5278, 21.9145, 1.53858, 2.60308, 3.98397,
    5.71939, 7.85783, 10.2777, 60.0255, 87.9315, 112.511, 132.188, 147.132, 156.955, 48.082, 76.6991, 104.248,
    127.109, 144.69, 156.484, 33.7281, 59.2535, 88.1425, 114.847, 136.529, 151.598, 18.8724, 36.0446, 59.8441,
    86.8766, 112.628, 132.565, 6.40549, 12.6137, 22.6108, 36.7941, 54.4167, 72.2084, 2.39788, 4.59702,
    8.07262, 13.1547, 20.0126, 27.9104, 64.6277, 97.4879, 120.297, 136.081, 146.975, 153.22, 58.6965, 95.8579,
    120.786, 137.679, 149.435, 156.443, 48.1643, 90.5125, 119.511, 138.485, 151.744, 160.004, 32.1712,
    75.0631, 111.399, 135.111, 151.622, 162.39, 13.4069, 37.9099, 72.2041, 103.443, 128.301, 146.078, 5.20389,
    14.0165, 28.9036, 47.8742, 68.6015, 87.615, 66.0123, 95.154, 114.807, 128.459, 137.581, 142.161, 66.2122,
    97.0685, 117.352, 131.405, 140.866, 145.802, 64.6416, 98.7286, 120.057, 134.805, 144.868, 150.397,
    57.3714, 98.7532, 122.363, 138.595, 149.922, 156.615, 33.8452, 84.9227, 117.135, 138.557, 153.963,
    164.051, 14.862, 47.7059, 83.5315, 113.07, 136.204, 152.717, 60.6437, 85.9306, 103.882, 116.713, 125.285,
    129.179, 62.81, 89.1037, 107.506, 120.523, 129.182, 133.208, 65.1316, 92.7625, 111.765, 125.074, 133.927,
    138.203, 67.0592, 96.8917, 116.892, 130.795, 140.135, 144.946, 62.6633, 99.767, 122.637, 138.499, 149.532,
    155.969, 41.1573, 89.7818, 119.712, 140.104, 154.814, 164.37, 52.0823, 73.7946, 89.9566, 102.088, 110.565,
    114.285, 54.7058, 77.4726, 94.1929, 106.542, 115.019, 118.75, 58.0136, 82.1127, 99.4879, 112.078, 120.573,
    124.361, 62.2665, 88.1912, 106.405, 119.321, 127.925, 131.896, 67.1312, 96.4022, 116.161, 129.905,
    139.119, 143.81, 64.8873, 100.093, 122.469, 137.998, 148.757, 154.953,
)
# fmt: on
"""The filtered events' rms radius (mm) of the transport solution on TABLE_B x TABLE_G x
TABLE_DISTANCES, in that order (``studies/width_model_fit.py`` prints it)."""


def _events_interpolator() -> RegularGridInterpolator:
    table = np.asarray(EVENTS_TABLE).reshape(len(TABLE_B), len(TABLE_G), len(TABLE_DISTANCES))
    x = np.asarray(TABLE_DISTANCES)
    axes = (np.log(TABLE_B), np.log(1.0 - np.asarray(TABLE_G))[::-1], np.log(x))
    return RegularGridInterpolator(axes, np.log(table[:, ::-1, :] / x), method="pchip")


def width_model(
    quantity: str, scattering: ArrayLike, g: ArrayLike, distance: ArrayLike
) -> NDArray[np.float64]:
    """The model's rms radius ``quantity`` (one of :data:`QUANTITIES`) in mm at b (1/mm), HG g and
    distance x (mm); the arguments broadcast.

    >>> round(float(width_model("fluence_rms", 0.2, 0.9, 120.0)), 1)  # transport, one 4 mm bin: 162.2
    163.5
    """
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity = {quantity!r} is not valid; valid: {', '.join(QUANTITIES)}")
    b, gg, x = _checked(scattering, g, distance)
    if quantity == "fluence_rms":
        return x * np.exp(design_matrix(b, gg, x) @ np.asarray(FLUENCE_COEFFICIENTS))
    points = np.stack([np.log(b), np.log(1.0 - gg), np.log(x)], axis=-1).reshape(-1, 3)
    return x * np.exp(_events_interpolator()(points).reshape(x.shape))
