"""How a run's slab tallies are measured: one frozen :class:`SlabOptions` carried to every estimator.

It holds every setting of the profiles, widths and fits of :mod:`mspsf.validate.batched` and
:mod:`mspsf.validate.dataset`. Defaults are the validation's, except the c_eff fit's weights
(:meth:`mspsf.runs.validation.ValidationConfig.slab_options` fits it unweighted). Lengths in mm.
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
"""Start of the default s0/k fit range, in mean free paths (1/b)."""

DEFAULT_ERROR_FLOOR = 0.03
"""The model error of each FWHM in the s0/k fits, relative (1)."""
FitWeights = Literal["statistical", "relative"]
"""s0/k fit weights: statistical error with the model floor in quadrature, or the floor alone."""


class FitSettings(Protocol):
    """What the s0/k fit reads of an options object (:class:`SlabOptions`, ``RadialOptions``)."""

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
