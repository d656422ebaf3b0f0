"""How a run's slab tallies are measured: one frozen object carried from the run to every estimator.

:class:`SlabOptions` holds every setting of the cross-section profiles, the widths and the fits of
:mod:`mspsf.validate.batched` and :mod:`mspsf.validate.dataset`, so a setting is named once (here)
and travels as one argument instead of a chain of keywords. Its defaults are the validation's, but for
the c_eff fit's weights (the validation fits the axial decay unweighted,
:meth:`mspsf.runs.validation.ValidationConfig.slab_options`). Lengths in mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

from mspsf.validate.half_maximum import PeakMethod

__all__ = [
    "DEFAULT_DECADES",
    "DEFAULT_ERROR_FLOOR",
    "DEFAULT_FLOOR",
    "DEFAULT_MIN_MFP",
    "FitSettings",
    "FitWeights",
    "SlabOptions",
]

DEFAULT_FLOOR = 0.15
"""Default lower end of the Gaussian-fit window, as a fraction of the peak height."""
DEFAULT_DECADES = 3.0
"""Default extent of the attenuation fit range, in decades of E below E(start)."""
DEFAULT_MIN_MFP = 10.0
"""Start of the default s0/k fit range, in mean free paths (1/b); see :mod:`mspsf.validate.shift_factor`."""

DEFAULT_ERROR_FLOOR = 0.03
"""The model error of each FWHM in the s0/k fits, relative (the model's shape does not match the
measured curve exactly: chi^2/dof up to 40 with statistical errors alone)."""
FitWeights = Literal["statistical", "relative"]
"""How the s0/k fits weight each FWHM: by its statistical error with the model floor in quadrature, or
by the model floor alone (relative least squares)."""


class FitSettings(Protocol):
    """What the s0/k fit reads of an options object (:class:`SlabOptions` and the radial analysis's
    ``RadialOptions`` both have it)."""

    @property
    def min_mfp(self) -> float:
        """The default fit range's start, mean free paths."""

    @property
    def level(self) -> float:
        """Probability content of every interval."""


@dataclass(frozen=True)
class SlabOptions:
    """The settings of the slab analysis (profiles -> widths -> s0/k and c_eff fits)."""

    window: float | None = None
    """Full width along x of a cross-section's averaging window, mm (None: 3 bins)."""
    peak: PeakMethod = "quadratic"
    """How a FWHM reads the peak (:func:`mspsf.validate.half_maximum.fwhm`)."""
    gaussian_floor: float = DEFAULT_FLOOR
    """The Gaussian core fit's floor, a fraction of the peak (:func:`mspsf.validate.gaussian_fit`)."""
    rms_window: float | None = None
    """Half width of the rms width's window, mm (None: the whole profile)."""
    center: float | None = None
    """A fixed profile centre for the rms width and the Gaussian core, mm (None: fitted)."""
    min_mfp: float = DEFAULT_MIN_MFP
    """The s0/k fit starts this many mean free paths from the entry (default fit range)."""
    fit_weighted: bool = True
    """Weight the s0/k fit (``weights``); False: unweighted."""
    weights: FitWeights = "relative"
    """How the weighted s0/k fit weights each FWHM (:func:`mspsf.validate.batched.fit_errors`)."""
    relative_error_floor: float = DEFAULT_ERROR_FLOOR
    """The relative model error of each FWHM in the s0/k fit."""
    decades: float = DEFAULT_DECADES
    """The c_eff fit's range in decades of decay (default range rule)."""
    attenuation_weighted: bool = True
    """Weight the c_eff fit by the standard errors of the mean."""
    level: float = 0.95
    """Probability content of every interval."""

    def __post_init__(self) -> None:
        if not 0.0 < self.level < 1.0:
            raise ValueError(f"level = {self.level!r} is outside the valid range 0 < level < 1")
        if self.relative_error_floor < 0:
            raise ValueError(f"relative_error_floor = {self.relative_error_floor!r} is negative; valid: >= 0")
        if self.weights not in ("statistical", "relative"):
            raise ValueError(f"weights = {self.weights!r} is not valid; valid: 'statistical', 'relative'")
        if self.window is not None and not self.window >= 0:
            raise ValueError(f"window = {self.window!r} mm is not valid; expected >= 0 or None")
