"""The radial second-moment radius (mm) of a round beam from its laser-plane profile, with intervals.

:func:`radial_second_moment` reads one profile, :func:`second_moment_table` a dataset's, with delete-one
jackknife intervals over batches. The formula and its bias on a cut-off profile: docs/estimators.md.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from mspsf.validate.dataset import profiles_from_dataset
from mspsf.validate.estimate import Estimate, estimate_columns
from mspsf.validate.jackknife import jackknife
from mspsf.validate.profiles import check_axis

__all__ = ["CONE_FILL", "fills_cone", "radial_second_moment", "second_moment_table"]

CONE_FILL = 0.8
"""A cone radius above this fraction of the flat-profile value ``S / sqrt(2)`` is set by the window."""


def fills_cone(radius: ArrayLike, depth: ArrayLike) -> NDArray[np.bool_]:
    """Where a cone radius (mm) within ``|z| <= depth`` (mm) exceeds :data:`CONE_FILL` x ``depth / sqrt(2)``.

    >>> fills_cone([10.0, 40.0], [60.0, 60.0]).tolist()
    [False, True]
    """
    r = np.asarray(radius, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return r > CONE_FILL * np.asarray(depth, dtype=np.float64) / math.sqrt(2.0)


def radial_second_moment(z: ArrayLike, profile: ArrayLike, *, window: float | None = None) -> Estimate:
    """``sqrt(sum |z|^3 f / sum |z| f)``, the radial second-moment radius (mm) of a laser-plane profile.

    ``window`` (mm): only bins with ``|z| <= window`` (the depth: the 45 degree cone). NaN with a reason
    for non-finite values or no positive weight; ValueError for a bad shape or window.

    >>> z = np.arange(-300.0, 301.0)
    >>> round(radial_second_moment(z, np.exp(-(z**2) / 200.0)).value, 2)  # sigma 10 mm: sqrt(2) sigma
    14.15
    """
    zz = check_axis("z", z, min_size=3)
    f = np.asarray(profile, dtype=np.float64)
    if f.shape != zz.shape:
        raise ValueError(f"profile has shape {f.shape}; expected a 1-D profile of shape {zz.shape} like z")
    if not np.all(np.isfinite(f)):
        return Estimate.failed("profile holds non-finite values")
    a = np.abs(zz)
    if window is not None:
        if not (math.isfinite(window) and window > 0):
            raise ValueError(f"window = {window!r} is not valid; expected a half-width > 0 mm")
        f = np.where(a <= window, f, 0.0)
    weight = float(np.sum(a * f))
    if not weight > 0:
        return Estimate.failed("profile has no positive weight off the axis")
    moment = float(np.sum(a**3 * f)) / weight
    if not moment > 0:
        return Estimate.failed("radial second moment is not positive")
    return Estimate(math.sqrt(moment))


def second_moment_table(
    ds: xr.Dataset,
    distances: ArrayLike,
    *,
    variable: str = "fluence_scattered",
    window: float | None = None,
    cone: bool = False,
    level: float = 0.95,
) -> xr.Dataset:
    """Second-moment radius (mm) of a dataset's profiles at ``distances`` (mm), jackknife over batches.

    Profiles of :func:`mspsf.validate.dataset.profiles_from_dataset`; ``cone=True`` keeps ``|z| <=
    distance``. Variables ``r2``, ``r2_low``, ``r2_high``, ``r2_stderr``, ``r2_reason`` over ``distance``.

    >>> from mspsf.validate.examples import example_dataset
    >>> t = second_moment_table(example_dataset(), [30.5], variable="fluence_scattered")
    >>> t.r2.attrs["units"], bool(t.r2.item() > 0)
    ('mm', True)
    """
    prof = profiles_from_dataset(ds, distances, variable=variable, window=window)
    z = prof["z"].values
    batches = np.asarray(prof.values, dtype=np.float64)  # (batch, distance, z)
    nb = batches.shape[0]
    cones = [float(v) if cone else None for v in prof["distance"].values]
    estimates = [
        Estimate.failed(str(reason))
        if reason
        else jackknife(batches[:, j], functools.partial(radial_second_moment, z, window=c), level=level)
        for j, (c, reason) in enumerate(zip(cones, prof["reason"].values, strict=True))
    ]
    mm = {"units": "mm"}
    return xr.Dataset(
        estimate_columns("r2", estimates, mm),
        coords={"distance": ("distance", prof["distance"].values, mm)},
        attrs={"variable": variable, "confidence_level": level, "n_batches": nb, "cone": int(cone)},
    )
