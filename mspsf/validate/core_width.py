"""The core-FWHM model of issue 25: the smooth-core FWHM of the modelled scattered profiles.

:func:`core_fwhm` applies the Monte Carlo's statistic (:func:`mspsf.validate.radial.fwhm_smooth`) to
the profile of :func:`mspsf.model.core_profile.model_profile` (exact once-scattered part plus the
transport solution's tabulated halo), so the model's FWHM jumps where the solver's does (a narrow
once-scattered core giving way to the halo). The tank's absorption, length and 5 degree filter only;
b 0.01-1 /mm, HG g 0.5-0.95, x 30-180 mm. Errors against the solver: docs/transport.md. Lengths in mm.
"""

from __future__ import annotations

from mspsf.model.core_profile import R_EDGES, model_profile
from mspsf.validate.radial import fwhm_smooth

__all__ = ["QUANTITIES", "core_fwhm"]

QUANTITIES = {"fluence_fwhm": "radial_fluence", "events_fwhm": "radial_slice"}
"""The model's quantities and the tally each is the core FWHM of."""


def core_fwhm(quantity: str, scattering: float, g: float, distance: float) -> float:
    """The modelled smooth-core FWHM (mm) of ``quantity`` (one of :data:`QUANTITIES`) at b (1/mm), HG g
    and distance x (mm); NaN where the statistic finds no core (as on the solver's profile).

    >>> round(core_fwhm("fluence_fwhm", 0.2, 0.9, 120.0), 1)  # Monte Carlo, 1e7: 167.84 [167.32, 168.36]
    167.3
    """
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity = {quantity!r} is not valid; valid: {', '.join(QUANTITIES)}")
    return fwhm_smooth(R_EDGES, model_profile(QUANTITIES[quantity], scattering, g, distance)).value
