"""The tank's scattered profiles near the axis without a solve: the exact once-scattered part plus a
tabulated halo (issue 25's core-FWHM model; the FWHM itself: :mod:`mspsf.validate.core_width`).

The smooth-core FWHM of the scattered fluence and of the filtered event density jumps where a narrow
once-scattered core on the axis gives way to the halo of the light scattered twice or more, so no
surface in (b, g, x) holds it (docs/transport.md). This module gives the profile the statistic is
applied to, on the Monte Carlo's 1 mm annuli to 500 mm and averaged over 12 mm in x around the
distance (three 4 mm bins), per launched photon (fluence 1/mm^2, events 1/mm^3):

    profile(r) = single(r) + halo(r),

* ``single``: the exact once-scattered part (:func:`mspsf.model.transport_single.single_scattered_bins`,
  about 0.1 s);
* ``halo``: ``ln halo`` of the transport solution (:mod:`mspsf.model.transport`, 3 polar nodes per
  panel up to g = 0.9 and the forward peak's 5-8 above: ``studies/width_model_grid.py``'s
  ``grid_nodes``) tabulated at :data:`R_TABLE` on a grid of media and distances (25 b log-spaced over
  0.01-1 /mm x 10 g log-spaced in 1 - g over 0.5-0.95 x x = 30, 60, ..., 180 mm: the ``dense`` set of
  ``studies/width_model_grid.py``), stored in ``core_halo_table.npz`` beside this module
  (:data:`TABLE_FILE`, 0.65 MB), and interpolated monotonically (PCHIP) in (ln b, ln(1 - g), ln x),
  then linearly in ln r. (On the rms model's 7 x 6 grid the interpolation in the medium left FWHMs up
  to 20 % off.)

The tank's absorption (0.0003 /mm), length (184 mm) and 5 degree filter only; domain b 0.01-1 /mm,
g 0.5-0.95, x 30-180 mm (:data:`mspsf.model.width_model.DOMAIN`; outside it raises). Lengths in mm,
coefficients in 1/mm.
"""

from __future__ import annotations

import math
from functools import cache, lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import RegularGridInterpolator

from mspsf.model.transport_single import single_scattered_bins
from mspsf.model.width_model import DOMAIN
from mspsf.scene import HenyeyGreenstein, Medium

__all__ = [
    "ABSORPTION",
    "LENGTH",
    "MAX_ANGLE",
    "R_EDGES",
    "R_TABLE",
    "TABLE_FILE",
    "VARIABLES",
    "halo_values",
    "model_profile",
    "profile_from_halo",
]

ABSORPTION = 0.0003
LENGTH = 184.0
MAX_ANGLE = math.radians(5.0)
VARIABLES = ("radial_fluence", "radial_slice")
R_EDGES = np.arange(0.0, 501.0)
_CENTRES = 0.5 * (R_EDGES[1:] + R_EDGES[:-1])
R_TABLE = np.geomspace(_CENTRES[0], _CENTRES[-1], 64)
"""Radii (mm) of the halo's table: 64 log-spaced annulus centres 0.5-499.5 mm (32 left a core FWHM
6.7 % off where the once-scattered cusp meets the halo: docs/transport.md)."""
DX = 4.0
WINDOW = 12.0
"""The profile at x is the mean of the Monte Carlo's 4 mm x bins (edges at multiples of 4 mm) whose
centres lie within ``WINDOW / 2`` of x, as :func:`mspsf.validate.radial_profiles.radial_profiles`
takes it (three bins, four where x is a bin edge)."""
TABLE_FILE = Path(__file__).with_name("core_halo_table.npz")
"""``ln_halo`` (b, g, x, variable, R_TABLE) on the grid ``scattering`` (1/mm) x ``g`` (ascending in
1 - g) x ``distance`` (mm), written by ``studies/width_model_core.py --write``."""


def halo_values(halo: NDArray[np.float64]) -> NDArray[np.float64]:
    """ln of one halo profile on R_EDGES at R_TABLE (linear in ln r between annulus centres; values
    below 1e-12 of its maximum clipped there)."""
    positive = np.maximum(halo, 1e-12 * np.max(halo))
    return np.interp(np.log(R_TABLE), np.log(_CENTRES), np.log(positive))


def profile_from_halo(single: NDArray[np.float64], ln_halo: NDArray[np.float64]) -> NDArray[np.float64]:
    """``single`` (on R_EDGES) plus the halo ``exp(ln_halo)`` (at R_TABLE) taken linearly in ln r."""
    return single + np.exp(np.interp(np.log(_CENTRES), np.log(R_TABLE), ln_halo))


@cache
def _interpolator() -> RegularGridInterpolator:
    with np.load(TABLE_FILE) as data:
        axes = (np.log(data["scattering"]), np.log(1.0 - data["g"]), np.log(data["distance"]))
        return RegularGridInterpolator(axes, data["ln_halo"].astype(np.float64), method="pchip")


@lru_cache(maxsize=16)
def _single(b: float, g: float, x: float) -> NDArray[np.float64]:
    """The exact once-scattered profiles (variable, annulus) averaged over the x bins of WINDOW (kept
    for the last few calls: both variables come from one evaluation)."""
    medium = Medium(ABSORPTION, b, HenyeyGreenstein(g))
    edges = np.arange(0.0, LENGTH + DX / 2, DX)
    centres = 0.5 * (edges[1:] + edges[:-1])
    inside = np.flatnonzero(np.abs(centres - x) <= WINDOW / 2 + 1e-9 * DX)
    x_edges = edges[inside[0] : inside[-1] + 2]
    fluence, events = single_scattered_bins(medium, LENGTH, R_EDGES, x_edges, MAX_ANGLE)
    return np.stack([fluence.mean(axis=1), events.mean(axis=1)])


def model_profile(variable: str, scattering: float, g: float, distance: float) -> NDArray[np.float64]:
    """The modelled scattered profile of ``variable`` (``radial_fluence`` or ``radial_slice``) on
    R_EDGES at b (1/mm), HG g and distance x (mm), per launched photon."""
    if variable not in VARIABLES:
        raise ValueError(f"variable = {variable!r} is not valid; valid: {', '.join(VARIABLES)}")
    for (name, (low, high)), value in zip(DOMAIN.items(), (scattering, g, distance), strict=True):
        if not (math.isfinite(value) and low * (1 - 1e-12) <= value <= high * (1 + 1e-12)):
            raise ValueError(f"{name} = {value!r} is outside the model's domain [{low}, {high}]")
    v = VARIABLES.index(variable)
    point = [math.log(scattering), math.log(1.0 - g), math.log(distance)]
    ln_halo = _interpolator()([point])[0, v]
    return profile_from_halo(_single(scattering, g, distance)[v], ln_halo)
