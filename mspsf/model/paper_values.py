"""The values the paper states for its model, which the validation judges (Premoze et al. 2004)."""

from __future__ import annotations

from mspsf.model.spread import DEFAULT_CORRECTION

__all__ = ["PAPER_VALUES"]

PAPER_VALUES = {"s0": 8.0, "k": DEFAULT_CORRECTION, "c_eff_over_c": 0.45}
"""The onset shift in mean free paths (section 3.3), the correction factor on eq. 1's variance (2/3,
section 3.2) and the effective attenuation over the extinction of the densest medium (about 0.45,
Fig. 5)."""
