"""Closed forms of the multiple-scattering PSF model (numpy/scipy only, float64, vectorised).

Units: lengths in mm, coefficients in 1/mm, angles in rad; optical paths in mean free paths.

- :mod:`~mspsf.model.phase_moments`: ``<theta^2>`` (eq. 2, exact, not ``2 (1 - g)``) and ``g``.
- :mod:`~mspsf.model.spread`: the beam variance (eq. 1, with the 2/3 correction by default; a tanh
  alternative), its optical form (eq. 18) and the FWHM with the 8/b shift (section 3.3). The
  ``*_coefficients`` functions take coefficient arrays for sweeps.
- :mod:`~mspsf.model.limits`: the short and long limits of eq. 1 and Tessendorf's.
- :mod:`~mspsf.model.attenuation`: Beer-Lambert, effective and diffusion attenuation (Fig. 5).
- :mod:`~mspsf.model.ms_phase`: the multiple-scattering phase function of Tessendorf & Wasson.
- :mod:`~mspsf.model.small_angle`: the small-angle approximation of a pencil beam's spread (a second
  theory beside the paper's, docs/small_angle.md); :mod:`~mspsf.model.diffusion`: slab diffusion.

>>> from mspsf.scene import HenyeyGreenstein, Medium
>>> m = Medium(absorption=0.0003, scattering=0.4611, phase=HenyeyGreenstein(0.9))
>>> spread_fwhm([100.0, 184.0], m).round(1)  # mm
array([119.8, 333.6])
"""

from mspsf.model.attenuation import beer_lambert, diffusion_attenuation, effective_attenuation
from mspsf.model.limits import (
    paper_long_limit,
    paper_short_limit,
    tessendorf_long_limit,
    tessendorf_short_limit,
)
from mspsf.model.ms_phase import ms_phase, ms_phase_norm, ms_scattering_order
from mspsf.model.phase_moments import mean_cosine, mean_square_angle
from mspsf.model.spread import (
    DEFAULT_CORRECTION,
    FWHM_FACTOR,
    spread_fwhm,
    spread_fwhm_coefficients,
    spread_variance,
    spread_variance_coefficients,
    spread_variance_optical,
    spread_variance_optical_coefficients,
)

__all__ = [
    "DEFAULT_CORRECTION",
    "FWHM_FACTOR",
    "beer_lambert",
    "diffusion_attenuation",
    "effective_attenuation",
    "mean_cosine",
    "mean_square_angle",
    "ms_phase",
    "ms_phase_norm",
    "ms_scattering_order",
    "paper_long_limit",
    "paper_short_limit",
    "spread_fwhm",
    "spread_fwhm_coefficients",
    "spread_variance",
    "spread_variance_coefficients",
    "spread_variance_optical",
    "spread_variance_optical_coefficients",
    "tessendorf_long_limit",
    "tessendorf_short_limit",
]
