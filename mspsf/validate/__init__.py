"""Analysis of Monte Carlo tallies: profiles -> widths -> fits -> reference check (arrays in, numbers out).

Pure numpy/scipy/xarray, never Dr.Jit or Mitsuba. Lengths in mm, coefficients in 1/mm, the shift s0 in
mean free paths (1/b). Bad data (an empty profile, too few points, a distance outside the tally) gives a
NaN :class:`Estimate` with a reason; programmer errors (shapes, dims) raise ValueError naming the
parameter. Each module's one job: ``docs/architecture.md``; :mod:`~mspsf.validate.examples` (a
synthetic dataset with known answers, for the examples) is not imported here.
"""

from mspsf.validate.attenuation import AttenuationFit, attenuation_range, fit_attenuation, scene_fit_range
from mspsf.validate.batched import (
    WIDTH_STATISTICS,
    attenuation_from_batches,
    shift_factor_from_profiles,
    width_quantities,
    width_table,
)
from mspsf.validate.dataset import (
    attenuation_from_dataset,
    default_distances,
    medium_from_dataset,
    profiles_from_dataset,
    shift_factor_from_dataset,
    widths_from_dataset,
)
from mspsf.validate.estimate import Estimate
from mspsf.validate.gaussian_core import GaussianFit, gaussian_fit, missed_fraction
from mspsf.validate.half_maximum import GAUSSIAN_FWHM, fwhm, peak_height
from mspsf.validate.jackknife import jackknife, jackknife_estimate, jackknife_interval, standard_error
from mspsf.validate.options import SlabOptions
from mspsf.validate.profiles import Profile, bin_edges, cross_section, cross_sections, subtract_uncollided
from mspsf.validate.quantities import collect_quantities, quantity_name
from mspsf.validate.reference_file import (
    ReferenceEntry,
    Source,
    load_reference_file,
)
from mspsf.validate.regression import FAILING, CheckResult, all_passed, check, summarize
from mspsf.validate.rms import rms_width
from mspsf.validate.shift_factor import ShiftFactorFit, fit_shift_factor, fwhm_model

__all__ = [
    "FAILING",
    "GAUSSIAN_FWHM",
    "WIDTH_STATISTICS",
    "AttenuationFit",
    "CheckResult",
    "Estimate",
    "GaussianFit",
    "Profile",
    "ReferenceEntry",
    "ShiftFactorFit",
    "SlabOptions",
    "Source",
    "all_passed",
    "attenuation_from_batches",
    "attenuation_from_dataset",
    "attenuation_range",
    "bin_edges",
    "check",
    "collect_quantities",
    "cross_section",
    "cross_sections",
    "default_distances",
    "fit_attenuation",
    "fit_shift_factor",
    "fwhm",
    "fwhm_model",
    "gaussian_fit",
    "jackknife",
    "jackknife_estimate",
    "jackknife_interval",
    "load_reference_file",
    "medium_from_dataset",
    "missed_fraction",
    "peak_height",
    "profiles_from_dataset",
    "quantity_name",
    "rms_width",
    "scene_fit_range",
    "shift_factor_from_dataset",
    "shift_factor_from_profiles",
    "standard_error",
    "subtract_uncollided",
    "summarize",
    "width_quantities",
    "width_table",
    "widths_from_dataset",
]
