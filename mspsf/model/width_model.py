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
fitted to the transport solution (:mod:`mspsf.model.transport`, 3 polar nodes per panel) on a grid of
42 media and checked on 110 held-out media drawn at random (``studies/width_model_fit.py``; the
errors are in docs/transport.md). They hold only for the tank's absorption, length and filter. The core
FWHMs are not surfaces or tables of widths (neither holds them within 5 %): their model applies the
statistic to a modelled profile (:mod:`mspsf.model.core_profile`, :mod:`mspsf.validate.core_width`).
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
    0.58215802, -0.70283646, 0.0046928004, -0.014890489, 0.00011350167, -0.0068307064, -0.026710603,
    0.066785384, -0.021387319, -0.0029995636, 0.001806493, -0.057439344, 0.0063777438, 0.0021096012,
    0.00047493845, 0.0051160309, -0.0010173488, 0.00046071693, 0.00069332816, -0.00044803351,
    -2.1596831e-06, -0.14580388, 0.19651084, -0.050829065, -0.0088597804, 0.0018859546, -0.2978234,
    0.0028875362, 0.0073028719, 0.00052331083, 0.082748678, -0.01681233, 0.0017871237, 0.00076484646,
    0.0010152523, -0.0015773763, -0.14238729, -0.044793964, -0.00095131307, 0.0046967797, 0.14673003,
    -0.016061388, 0.0050688763, 0.00074351051, 0.0057194497, -0.016069584, 0.020769041, -4.5938276e-05,
    0.011597036, 0.013894459, -0.00036385847, -0.040810445, 0.01452931, 0.0091744279, -0.037743372,
    -0.0056233253,
)
# fmt: on
"""The fluence's ``c_ijl`` in the order of ``_exponents(5)`` (``studies/width_model_fit.py`` prints them)."""

# fmt: off
EVENTS_TABLE: tuple[float, ...] = (
    46.2881, 55.9553, 65.5686, 75.1889, 84.5302, 92.6827, 30.291, 37.6187, 45.372, 53.6154, 62.107,
    69.9956, 17.0503, 21.6745, 26.9136, 32.8645, 39.3984, 45.8872, 7.5375, 9.84867, 12.6731, 16.0955,
    20.0801, 24.2903, 2.33413, 3.4173, 4.7507, 6.35961, 8.2135, 10.1989, 1.39066, 2.29919, 3.24533,
    4.36814, 5.56314, 6.81045, 54.8809, 72.6036, 90.0247, 106.624, 121.71, 133.713, 39.4858, 54.821,
    71.2424, 88.1359, 104.566, 118.509, 24.5478, 35.5482, 48.5273, 63.2502, 78.9976, 93.6704, 11.9332,
    17.8236, 25.4501, 35.0205, 46.4194, 58.3392, 3.61604, 5.58731, 8.28121, 11.9022, 16.5601, 21.9371,
    1.74821, 2.85699, 4.13793, 5.84729, 7.92481, 10.3088, 60.0317, 87.9361, 112.515, 132.194, 147.142,
    156.968, 48.0915, 76.7062, 104.255, 127.114, 144.696, 156.491, 33.7418, 59.2621, 88.1503, 114.851,
    136.53, 151.6, 18.8959, 36.0554, 59.8512, 86.8822, 112.628, 132.561, 6.48239, 12.6545, 22.6225,
    36.7983, 54.4186, 72.2049, 2.6074, 4.70551, 7.97568, 12.9015, 19.5818, 27.3015, 64.6301, 97.4839,
    120.294, 136.083, 146.983, 153.232, 58.701, 95.8554, 120.784, 137.681, 149.441, 156.453, 48.1733,
    90.5123, 119.51, 138.485, 151.748, 160.011, 32.1895, 75.0653, 111.4, 135.111, 151.623, 162.393,
    13.4603, 37.9126, 72.1884, 103.419, 128.273, 146.053, 5.23596, 13.6225, 27.9273, 46.2146, 66.3005,
    84.8785, 66.0132, 95.1657, 114.82, 128.463, 137.575, 142.148, 66.2139, 97.0785, 117.363, 131.408,
    140.859, 145.788, 64.645, 98.7365, 120.066, 134.807, 144.861, 150.384, 57.3777, 98.7581, 122.369,
    138.596, 149.916, 156.603, 33.8599, 84.9099, 117.125, 138.555, 153.968, 164.06, 14.5636, 46.3215,
    81.3465, 110.789, 134.21, 151.123, 60.6438, 85.9307, 103.882, 116.714, 125.285, 129.179, 62.8101,
    89.1037, 107.506, 120.523, 129.182, 133.209, 65.1317, 92.7626, 111.765, 125.074, 133.928, 138.203,
    67.0593, 96.8918, 116.892, 130.796, 140.135, 144.946, 62.6612, 99.7707, 122.646, 138.511, 149.548,
    155.988, 40.3112, 88.7217, 119.117, 139.911, 154.967, 164.819, 52.0823, 73.7946, 89.9567, 102.088,
    110.565, 114.285, 54.7058, 77.4726, 94.1929, 106.542, 115.019, 118.75, 58.0136, 82.1127, 99.4879,
    112.078, 120.573, 124.361, 62.2666, 88.1913, 106.405, 119.321, 127.925, 131.896, 67.1395, 96.415,
    116.175, 129.92, 139.136, 143.828, 64.5239, 100.192, 122.789, 138.479, 149.385, 155.725,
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
    163.7
    """
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity = {quantity!r} is not valid; valid: {', '.join(QUANTITIES)}")
    b, gg, x = _checked(scattering, g, distance)
    if quantity == "fluence_rms":
        return x * np.exp(design_matrix(b, gg, x) @ np.asarray(FLUENCE_COEFFICIENTS))
    points = np.stack([np.log(b), np.log(1.0 - gg), np.log(x)], axis=-1).reshape(-1, 3)
    return x * np.exp(_events_interpolator()(points).reshape(x.shape))
