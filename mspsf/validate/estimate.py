"""The value every analysis step returns: a number, its interval, and why it is NaN when it is.

Bad data (an empty profile, a fit with too few points) gives an :class:`Estimate` with a NaN ``value``
and a ``reason`` in words, never an exception; programmer errors (wrong shapes or dimension names)
raise ValueError naming the parameter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy import stats

__all__ = ["Estimate", "critical_value", "estimate_columns", "t_quantile", "welch_dof"]

NAN = float("nan")


def t_quantile(level: float, dof: float) -> float:
    """Student-t quantile of a central interval of probability ``level`` (``dof`` = inf: the normal).

    >>> round(t_quantile(0.95, math.inf), 3)
    1.96
    """
    if not 0.0 < level < 1.0:
        raise ValueError(f"level = {level!r} is outside the valid range 0 < level < 1")
    if not dof > 0:
        raise ValueError(f"dof = {dof!r} is not positive; need at least one degree of freedom")
    q = 0.5 + level / 2.0
    return float(stats.norm.ppf(q)) if math.isinf(dof) else float(stats.t.ppf(q, dof))


def welch_dof(se_a: float, dof_a: float, se_b: float, dof_b: float) -> float:
    """Welch-Satterthwaite degrees of freedom of ``sqrt(se_a^2 + se_b^2)``.

    >>> welch_dof(1.0, 7, 1.0, 7)
    14.0
    """
    va, vb = se_a**2, se_b**2
    if va + vb == 0:
        return math.inf
    return (va + vb) ** 2 / (va**2 / dof_a + vb**2 / dof_b)


def critical_value(n_entries: int, dof: float, alpha: float = 0.05) -> float:
    """Two-sided Student-t critical value at ``alpha / n_entries`` (Bonferroni over the entries).

    >>> round(critical_value(1, math.inf), 3), round(critical_value(170, math.inf), 2)
    (1.96, 3.62)
    """
    if n_entries < 1:
        raise ValueError(f"n_entries = {n_entries!r} is not valid; expected >= 1")
    if not 0 < alpha < 1:
        raise ValueError(f"alpha = {alpha!r} is outside the valid range 0 < alpha < 1")
    q = alpha / (2.0 * n_entries)
    return float(stats.norm.isf(q) if math.isinf(dof) else stats.t.isf(q, dof))


@dataclass(frozen=True)
class Estimate:
    """A number in its quantity's unit (mm, mean free paths, 1/mm, 1), with ``stderr`` and a central
    interval ``[low, high]`` of probability ``level`` (NaN bounds and level: no interval); ``reason``
    says why the value (or interval) is NaN, else "". ``method``: ``"covariance"``, ``"jackknife-t"``,
    ``"standard-error"`` or ``""``; ``note``: a non-fatal remark (e.g. which fit an interval is from).

    >>> e = Estimate(2.0, 1.5, 2.5, stderr=0.25, level=0.95, method="covariance")
    >>> e.ok, e.half_width
    (True, 0.5)
    >>> bad = Estimate.failed("profile has no signal (all zeros)")
    >>> bad.ok, bad.reason
    (False, 'profile has no signal (all zeros)')
    """

    value: float
    low: float = NAN
    high: float = NAN
    stderr: float = NAN
    level: float = NAN
    method: str = ""
    reason: str = ""
    note: str = ""

    def __post_init__(self) -> None:
        for name in ("value", "low", "high", "stderr", "level"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @classmethod
    def failed(cls, reason: str, note: str = "") -> Estimate:
        """An all-NaN estimate carrying ``reason``."""
        return cls(NAN, reason=reason, note=note)

    @property
    def ok(self) -> bool:
        """True when ``value`` is finite."""
        return math.isfinite(self.value)

    @property
    def has_interval(self) -> bool:
        """True when both interval bounds are finite."""
        return math.isfinite(self.low) and math.isfinite(self.high)

    @property
    def half_width(self) -> float:
        """Half the interval length (NaN without an interval)."""
        return (self.high - self.low) / 2.0 if self.has_interval else NAN

    def with_interval(
        self, low: float, high: float, *, stderr: float, level: float, method: str, note: str = ""
    ) -> Estimate:
        """A copy with another interval (e.g. a jackknife interval on a fitted value)."""
        return Estimate(
            self.value, low, high, stderr=stderr, level=level, method=method, reason=self.reason, note=note
        )

    def scaled(self, factor: float) -> Estimate:
        """The estimate of ``value * factor`` (interval scaled too; ``factor`` > 0).

        >>> Estimate(0.2, 0.1, 0.3, stderr=0.05).scaled(2.0).high
        0.6
        """
        if not factor > 0:
            raise ValueError(f"factor = {factor!r} is not positive")
        return Estimate(
            self.value * factor,
            self.low * factor,
            self.high * factor,
            stderr=self.stderr * factor,
            level=self.level,
            method=self.method,
            reason=self.reason,
            note=self.note,
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain fields (floats may be NaN), for JSON or NetCDF attributes."""
        return asdict(self)

    def __format__(self, spec: str) -> str:
        spec = spec or ".4g"
        if not self.ok:
            return f"nan ({self.reason})" if self.reason else "nan"
        if not self.has_interval:
            return format(self.value, spec)
        return f"{self.value:{spec}} [{self.low:{spec}}, {self.high:{spec}}]"


def as_estimate(value: Any) -> Estimate:
    """``value`` as an :class:`Estimate` (a float becomes one without an interval)."""
    if isinstance(value, Estimate):
        return value
    number = float(np.asarray(value, dtype=np.float64))
    return Estimate(number) if math.isfinite(number) else Estimate.failed("value is NaN")


def estimate_columns(
    name: str, estimates: Sequence[Estimate], attrs: dict[str, Any] | None = None, dim: str = "distance"
) -> dict[str, tuple[str, np.ndarray, dict[str, Any]]]:
    """xarray variable tuples along ``dim``: ``name``, ``name_low``, ``name_high``, ``name_stderr`` (with
    ``attrs``, e.g. the unit) and ``name_reason`` ("" where fine); read back by
    :func:`mspsf.validate.width_quantities`."""
    attrs = attrs or {}
    columns = {
        f"{name}{suffix}": (dim, np.array([getattr(e, field) for e in estimates], dtype=float), attrs)
        for suffix, field in (("", "value"), ("_low", "low"), ("_high", "high"), ("_stderr", "stderr"))
    }
    columns[f"{name}_reason"] = (dim, np.array([e.reason for e in estimates], dtype=object), {})
    return columns
