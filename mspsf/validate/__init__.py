"""Analysis of Monte Carlo tallies: profiles -> widths -> fits -> reference check (arrays in, numbers out).

Pure numpy/scipy/xarray; never imports Dr.Jit or Mitsuba. Lengths are in mm, coefficients in 1/mm,
the shift s0 in mean free paths (1/b). Modules, one job each:

* :mod:`~mspsf.validate.estimate` - :class:`Estimate`, a value with its interval and a reason when NaN;
* :mod:`~mspsf.validate.profiles` - cross-section profiles of a (z, x) tally at given distances;
* :mod:`~mspsf.validate.half_maximum` - peak height and FWHM of one profile, the checks widths share;
* :mod:`~mspsf.validate.gaussian_core` - the Gaussian core of one profile and the missed fraction;
* :mod:`~mspsf.validate.rms` - the rms width of one profile;
* :mod:`~mspsf.validate.jackknife` - the delete-one jackknife over seed batches (the analysis'
  intervals) and the plain standard error;
* :mod:`~mspsf.validate.shift_factor` - the shift/factor fit of FWHM(S);
* :mod:`~mspsf.validate.attenuation` - the c_eff fit of the axial decay;
* :mod:`~mspsf.validate.fit_common` - the input checks and covariance intervals both fits share;
* :mod:`~mspsf.validate.radial_profiles`, :mod:`~mspsf.validate.radial`,
  :mod:`~mspsf.validate.radial_analysis` - the radial tallies' profiles, widths and fits;
* :mod:`~mspsf.validate.batched` - the above over batched arrays, with jackknife intervals;
* :mod:`~mspsf.validate.dataset` - thin wrappers taking a Monte Carlo run's xarray dataset;
* :mod:`~mspsf.validate.options` - :class:`SlabOptions`, every setting of the slab analysis in one object;
* :mod:`~mspsf.validate.quantities` - names of checked quantities (``"s0[b=0.4611]"``);
* :mod:`~mspsf.validate.reference_file` - reference files (values with standard errors);
* :mod:`~mspsf.validate.reference_making` - making one from a reference run and its calibration runs;
* :mod:`~mspsf.validate.regression` - the regression check against them;
* :mod:`~mspsf.validate.examples` - a small synthetic dataset with known answers, for the docstrings'
  examples (not imported here).

Bad data (an empty profile, too few points, a distance outside the tally) gives NaN with a reason,
never an exception; programmer errors (wrong shapes or dims) raise ValueError naming the parameter.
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
