"""Input checks shared by the model functions (private).

Every check raises :class:`ValueError` naming the parameter, the offending value and the valid
range, as DESIGN.md asks; arrays are returned as float64.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from mspsf.scene import HenyeyGreenstein, Isotropic, Medium, PhaseFunction

FORMS = ("paper", "tanh")


def as_nonnegative_array(name: str, value: Any, unit: str = "") -> NDArray[np.float64]:
    """``value`` as a float64 array, or ValueError unless every entry is finite and >= 0."""
    valid = f"finite and >= 0{(' ' + unit) if unit else ''}"
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number; valid range: {valid}") from None
    finite = np.isfinite(array)
    bad = ~finite | (np.where(finite, array, 0.0) < 0)
    if np.any(bad):
        first = float(array[bad].flat[0])
        reason = "NaN" if np.isnan(first) else ("not finite" if np.isinf(first) else "negative")
        where = f" (first bad entry of {array.size})" if array.ndim else ""
        raise ValueError(f"{name} = {first!r}{where} is {reason}; valid range: {valid}")
    return array


def as_angle_array(name: str, value: Any) -> NDArray[np.float64]:
    """``value`` as a float64 array of angles, or ValueError unless every entry is in [0, pi]."""
    array = as_nonnegative_array(name, value, "rad")
    if np.any(array > np.pi):
        first = float(array[array > np.pi].flat[0])
        raise ValueError(f"{name} = {first!r} is above pi; valid range: 0 <= {name} <= pi rad")
    return array


def check_medium(medium: Any) -> Medium:
    """``medium`` itself, or ValueError unless it is a :class:`mspsf.scene.Medium`."""
    if not isinstance(medium, Medium):
        raise ValueError(f"medium = {medium!r} is not a Medium; valid: mspsf.scene.Medium(a, b, phase)")
    return medium


def check_phase(phase: Any) -> PhaseFunction:
    """``phase`` itself, or ValueError unless it is a phase function of :mod:`mspsf.scene`."""
    if not isinstance(phase, (HenyeyGreenstein, Isotropic)):
        raise ValueError(
            f"phase = {phase!r} is not a phase function; valid: HenyeyGreenstein(g) or Isotropic()"
        )
    return phase


def check_form(form: Any) -> str:
    """``form`` itself, or ValueError unless it is one of :data:`FORMS`."""
    if form not in FORMS:
        raise ValueError(f"form = {form!r} is not valid; valid values: {', '.join(map(repr, FORMS))}")
    return form


def finish(array: Any) -> NDArray[np.float64]:
    """The result as a float64 array, or a numpy float64 scalar if 0-d (like a ufunc's)."""
    array = np.asarray(array, dtype=np.float64)
    return array[()] if array.ndim == 0 else array
