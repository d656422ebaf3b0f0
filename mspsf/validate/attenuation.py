"""The effective attenuation c_eff of the axial energy density (the paper's Fig. 5, about 0.45 c).

:func:`fit_attenuation` fits ``log E(x) = const - c_eff x`` (x in mm, c_eff in 1/mm) over
:func:`scene_fit_range` (the validation's) or :func:`attenuation_range` (the default rule); batch
intervals: :mod:`mspsf.validate.batched`. Why these ranges: ``docs/validation.md``, ``docs/estimators.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.estimate import Estimate
from mspsf.validate.fit_common import (
    MIN_POINTS,
    check_positive,
    check_range,
    check_series,
    covariance_estimates,
    empty_range,
    not_computed,
    uses_batch_intervals,
)
from mspsf.validate.options import DEFAULT_DECADES, SlabOptions
from mspsf.validate.quantities import C_EFF, C_EFF_RATIO, quantity_name

__all__ = [
    "DEFAULT_START_MFP",
    "AttenuationFit",
    "FitRange",
    "attenuation_range",
    "fit_attenuation",
    "scene_fit_range",
]

DEFAULT_START_MFP = 3.0
"""Default start of the attenuation fit range, in mean free paths (1/c)."""
FitRange = tuple[float, float | None]
"""An attenuation fit range in mm: (low, high), or (start, None) for the default rule from a given start."""


@dataclass(frozen=True, eq=False)
class AttenuationFit:
    """Result of :func:`fit_attenuation`: ``c_eff`` (1/mm) and ``ratio`` c_eff / c (1) with covariance
    intervals; ``c_eff_interval`` and ``ratio_interval`` with intervals over seed batches (NaN with a reason
    if not computed); ``extinction`` c, ``scattering`` b (1/mm; NaN if not given); ``log_amplitude`` the
    fitted ``const``; ``fit_range`` (mm) the first and last distance fitted, and its reason; ``reason`` why
    the fit failed (else empty), ``note``."""

    c_eff: Estimate
    ratio: Estimate
    extinction: float
    fit_range: tuple[float, float]
    fit_range_reason: str
    scattering: float = math.nan
    log_amplitude: float = math.nan
    n_points: int = 0
    dof: int = 0
    chi2: float = math.nan
    c_eff_interval: Estimate = field(default_factory=not_computed)
    ratio_interval: Estimate = field(default_factory=not_computed)
    reason: str = ""
    note: str = ""

    @property
    def ok(self) -> bool:
        return self.c_eff.ok

    def predict(self, distance: ArrayLike) -> NDArray[np.float64]:
        """The fitted ``exp(const - c_eff x)`` at ``distance`` (mm)."""
        return np.exp(self.log_amplitude - self.c_eff.value * np.asarray(distance, dtype=np.float64))

    def quantities(self, interval: str = "batches") -> dict[str, Estimate]:
        """``{"c_eff[b=...]": ..., "c_eff_over_c[b=...]": ...}`` (labelled by c when b is unknown);
        ``interval`` as in :meth:`mspsf.validate.shift_factor.ShiftFactorFit.quantities`."""
        batched = uses_batch_intervals(interval, self.c_eff_interval)
        c_eff = self.c_eff_interval if batched else self.c_eff
        ratio = self.ratio_interval if batched else self.ratio
        labels = {"b": self.scattering} if math.isfinite(self.scattering) else {"c": self.extinction}
        return {quantity_name(C_EFF, **labels): c_eff, quantity_name(C_EFF_RATIO, **labels): ratio}


def scene_fit_range(extinction: float, length: float) -> tuple[float, float]:
    """The c_eff fit range (mm) of a tank of ``length`` mm at extinction c (1/mm): 3 to 23 mean free
    paths, cut 10 mm before the exit; for an unweighted fit (why: ``docs/validation.md``, step 4)."""
    return 3.0 / extinction, min(23.0 / extinction, length - 10.0)


def attenuation_range(
    distance: NDArray[np.float64],
    energy: NDArray[np.float64],
    *,
    extinction: float,
    start: float | None = None,
    decades: float = DEFAULT_DECADES,
) -> tuple[NDArray[np.bool_], str]:
    """The default fit range over ``distance`` (mm) as a mask, with its description: from the first positive
    E at >= ``start`` (default 3 / c mm) to before E falls ``decades`` below it or stops being positive.

    >>> x = np.arange(0.5, 50.0)
    >>> mask, why = attenuation_range(x, np.exp(-0.5 * x), extinction=0.5, decades=2.0)
    >>> x[mask][[0, -1]], why.split(" (")[0]
    (array([ 6.5, 15.5]), 'from 3 mean free paths')
    """
    c = check_positive("extinction", extinction)
    dec = check_positive("decades", decades)
    if start is None:
        start = DEFAULT_START_MFP / c
        start_text = (
            f"{DEFAULT_START_MFP:g} mean free paths ({start:.4g} mm, past the uncollided-dominated entry)"
        )
    else:
        start = float(start)
        start_text = f"{start:.4g} mm (given)"
    mask = np.zeros(distance.shape, dtype=bool)
    order = np.argsort(distance)
    candidates = [i for i in order if distance[i] >= start and np.isfinite(energy[i]) and energy[i] > 0]
    reason = f"from {start_text} to where E falls {dec:g} decades below E(start) or stops being positive"
    if not candidates:
        return mask, reason
    first = candidates[0]
    floor = energy[first] * 10.0 ** (-dec)
    for i in order[np.searchsorted(distance[order], distance[first]) :]:
        if not (np.isfinite(energy[i]) and energy[i] > 0 and energy[i] >= floor):
            break
        mask[i] = True
    return mask, reason


def fit_attenuation(
    distance: ArrayLike,
    energy: ArrayLike,
    energy_err: ArrayLike | None = None,
    *,
    extinction: float,
    scattering: float | None = None,
    fit_range: FitRange | None = None,
    options: SlabOptions = SlabOptions(),
) -> AttenuationFit:
    """Fit ``log E(x) = const - c_eff x`` to the axial energy density (or fluence) E, in any unit.

    ``distance`` x (mm); ``energy_err`` (optional) weights by ``(E / err)^2``; ``extinction`` c (1/mm) sets
    the default range and the ratio; ``scattering`` b (1/mm) names the quantities; ``fit_range`` (mm) is
    (low, high) or (start, None), the default rule from ``start``. NaN estimates with a reason when fewer
    than 3 points are usable or the range is empty; ValueError for invalid inputs.

    >>> x = np.arange(0.0, 100.0, 1.0)
    >>> fit = fit_attenuation(x, 5.0 * np.exp(-0.2 * x), extinction=0.4614, scattering=0.4611)
    >>> round(fit.c_eff.value, 6), round(fit.ratio.value, 4), fit.fit_range
    (0.2, 0.4335, (7.0, 41.0))
    """
    c = check_positive("extinction", extinction)
    b = math.nan if scattering is None else check_positive("scattering", scattering)
    x = check_series("distance", distance, None)
    e = check_series("energy", energy, x)
    err = None if energy_err is None else check_series("energy_err", energy_err, x)
    level = options.level
    if fit_range is not None and len(fit_range) != 2:
        raise ValueError(
            f"fit_range = {fit_range!r} is not valid; expected (low, high) or (start, None) in mm"
        )
    if fit_range is None or fit_range[1] is None:
        start = None if fit_range is None else fit_range[0]
        mask, range_reason = attenuation_range(x, e, extinction=c, start=start, decades=options.decades)
    elif empty_range(fit_range):  # e.g. a start of 3 / c beyond the end of the tank: NaN, not an error
        lo, hi = (float(v) for v in fit_range)
        range_reason = f"the fit range {lo:.4g} to {hi:.4g} mm is empty (it starts after it ends)"
        mask = np.zeros(x.shape, dtype=bool)
    else:
        lo, hi = check_range(fit_range)
        range_reason = "given by the caller"
        mask = np.isfinite(x) & (x >= lo) & (x <= hi) & np.isfinite(e) & (e > 0)
    if err is not None:
        good_err = np.isfinite(err) & (err > 0)
        note = (
            f"{int((mask & ~good_err).sum())} points without a usable error were dropped"
            if np.any(mask & ~good_err)
            else ""
        )
        mask &= good_err
    else:
        note = ""
    n = int(mask.sum())
    rng = (float(x[mask].min()), float(x[mask].max())) if n else (math.nan, math.nan)

    def failed(reason: str) -> AttenuationFit:
        return AttenuationFit(
            Estimate.failed(reason),
            Estimate.failed(reason),
            c,
            rng,
            range_reason,
            scattering=b,
            n_points=n,
            c_eff_interval=Estimate.failed(reason),
            ratio_interval=Estimate.failed(reason),
            reason=reason,
            note=note,
        )

    if n < MIN_POINTS:
        return failed(
            f"too few points: {n} distances with a positive E in the fit range ({range_reason}); "
            f"need >= {MIN_POINTS}"
        )
    xf, yf = x[mask], np.log(e[mask])
    sy = err[mask] / e[mask] if err is not None else np.ones_like(yf)
    design = np.column_stack([np.ones_like(xf), -xf]) / sy[:, None]
    theta, *_ = np.linalg.lstsq(design, yf / sy, rcond=None)
    resid = design @ theta - yf / sy
    dof = n - 2
    chi2 = float(resid @ resid)
    estimates, _, cov_reason = covariance_estimates(design, chi2, dof, err is not None, theta, level)
    c_eff = estimates[1]
    return AttenuationFit(
        c_eff,
        c_eff.scaled(1.0 / c),
        c,
        rng,
        range_reason,
        scattering=b,
        log_amplitude=float(theta[0]),
        n_points=n,
        dof=dof,
        chi2=chi2,
        reason=cov_reason,
        note=note,
    )
