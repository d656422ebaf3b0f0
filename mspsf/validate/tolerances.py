"""Regression tolerances: reference values of the checked quantities, and the check against them.

A tolerance file (TOML) holds, for every quantity the report checks, its reference value, an
absolute and/or relative tolerance, its unit, and where the reference came from::

    format = 1

    [source]                      # default provenance for quantities without their own
    run_id = "2025-01-07-dense"
    photons = 30000000
    date = "2025-01-07"
    code_version = "0.1.0+g1234abcd5678"

    [quantities."s0[b=0.4611]"]
    reference = 8.0
    abs_tol = 0.5
    rel_tol = 0.0
    unit = "mean free paths"
    description = "shift of the model curve"

    [quantities."fwhm[b=0.4611,x=50]"]
    reference = 12.3
    rel_tol = 0.03
    unit = "mm"
    [quantities."fwhm[b=0.4611,x=50]".source]   # optional, overrides [source]
    run_id = "..."
    photons = 100000000
    date = "2025-01-09"
    code_version = "0.1.0+g..."

Quantity names follow :func:`mspsf.validate.quantities.quantity_name`.

**Rule.** A measured quantity passes when it is finite and ``|measured - reference| <= tol`` with
``tol = max(abs_tol, rel_tol * |reference|)``. The measured interval does not change pass/fail (a wide
interval must not make a regression pass, a narrow one must not fail a run that is within tolerance);
it is reported, and when its half-width exceeds ``tol`` the message says the run is too noisy to
resolve the tolerance. A NaN measurement fails with its reason; a quantity in the file but not
measured fails as ``"missing"``; a quantity measured but not in the file is reported as
``"unreferenced"`` (not passed, not a regression).

Reading uses :mod:`tomllib` (Python >= 3.11) or the ``tomli`` package (3.10); writing uses the
``tomli-w`` package.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from mspsf.validate.estimate import Estimate, as_estimate

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "FORMAT_VERSION",
    "CheckResult",
    "Source",
    "Tolerance",
    "all_passed",
    "check",
    "load_tolerances",
    "summarize",
    "tolerances_from_measured",
    "write_tolerances",
]

FORMAT_VERSION = 1
Status = Literal["pass", "fail", "nan", "missing", "unreferenced"]

DEFAULT_UNITS = {
    "s0": "mean free paths",
    "k": "1",
    "c_eff": "1/mm",
    "c_eff_over_c": "1",
    "fwhm": "mm",
    "gaussian_sigma": "mm",
    "rms_width": "mm",
    "missed_fraction": "1",
}


@dataclass(frozen=True)
class Source:
    """Where a reference value came from.

    Attributes
    ----------
    run_id : str
        Identifier of the reference run (e.g. its report folder or store key).
    photons : int
        Photons launched in the reference run (all batches together).
    date : str
        ISO date of the run.
    code_version : str
        :func:`mspsf.version.code_version` of the run.
    note : str
        Anything else worth knowing (machine, backend, ...).
    """

    run_id: str
    photons: int
    date: str
    code_version: str
    note: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.run_id, str) or not self.run_id:
            raise ValueError(f"run_id = {self.run_id!r} is not valid; expected a non-empty string")
        photons = int(self.photons)
        if photons < 0 or photons != self.photons:
            raise ValueError(f"photons = {self.photons!r} is not valid; expected an integer >= 0")
        object.__setattr__(self, "photons", photons)
        object.__setattr__(self, "date", str(self.date))
        object.__setattr__(self, "code_version", str(self.code_version))

    def describe(self) -> str:
        return f"run {self.run_id}, {self.photons:,} photons, {self.date}, code {self.code_version}"

    def to_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "run_id": self.run_id,
            "photons": self.photons,
            "date": self.date,
            "code_version": self.code_version,
        }
        if self.note:
            data["note"] = self.note
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "source") -> Source:
        missing = [k for k in ("run_id", "photons", "date", "code_version") if k not in data]
        if missing:
            raise ValueError(f"{where} lacks {missing}; expected run_id, photons, date and code_version")
        unknown = set(data) - {"run_id", "photons", "date", "code_version", "note"}
        if unknown:
            raise ValueError(f"{where} has unknown keys {sorted(unknown)}")
        return cls(data["run_id"], data["photons"], data["date"], data["code_version"], data.get("note", ""))


@dataclass(frozen=True)
class Tolerance:
    """Reference value and tolerance of one quantity.

    ``tolerance = max(abs_tol, rel_tol * |reference|)`` must be > 0.

    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> t = Tolerance("k[b=0.4611]", 0.667, abs_tol=0.02, rel_tol=0.05, source=src)
    >>> round(t.tolerance, 5)
    0.03335
    """

    name: str
    reference: float
    abs_tol: float = 0.0
    rel_tol: float = 0.0
    unit: str = ""
    source: Source | None = None
    description: str = ""

    def __post_init__(self) -> None:
        for key in ("reference", "abs_tol", "rel_tol"):
            value = getattr(self, key)
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"quantity {self.name!r}: {key} = {value!r} is not a number") from None
            if not math.isfinite(number):
                raise ValueError(f"quantity {self.name!r}: {key} = {value!r} is not finite")
            if key != "reference" and number < 0:
                raise ValueError(f"quantity {self.name!r}: {key} = {value!r} is negative; expected >= 0")
            object.__setattr__(self, key, number)
        if not self.tolerance > 0:
            raise ValueError(
                f"quantity {self.name!r}: tolerance is zero (abs_tol = {self.abs_tol}, "
                f"rel_tol * |reference| = {self.rel_tol * abs(self.reference)}); "
                "give abs_tol > 0 or rel_tol > 0 with a non-zero reference"
            )
        if self.source is None:
            raise ValueError(f"quantity {self.name!r}: no source (run_id, photons, date, code_version) given")

    @property
    def tolerance(self) -> float:
        """The allowed ``|measured - reference|``, in the quantity's unit."""
        return max(self.abs_tol, self.rel_tol * abs(self.reference))

    def to_dict(self, with_source: bool = True) -> dict[str, Any]:
        data: dict[str, Any] = {"reference": self.reference, "abs_tol": self.abs_tol, "rel_tol": self.rel_tol}
        if self.unit:
            data["unit"] = self.unit
        if self.description:
            data["description"] = self.description
        if with_source and self.source is not None:
            data["source"] = self.source.to_dict()
        return data


@dataclass(frozen=True)
class CheckResult:
    """The outcome of checking one quantity.

    Attributes
    ----------
    name : str
        The quantity.
    status : {"pass", "fail", "nan", "missing", "unreferenced"}
        ``"nan"``: measured but NaN; ``"missing"``: in the tolerances, not measured;
        ``"unreferenced"``: measured, not in the tolerances.
    reference, tolerance : float
        NaN when unreferenced.
    measured : Estimate
        The measured value with its interval (NaN estimate when missing).
    deviation : float
        ``measured - reference`` (NaN when not computable).
    resolved : bool
        Whether the measured interval's half-width is within the tolerance (True without an interval).
    message : str
        One line naming the quantity and, for a failure, what regressed.
    """

    name: str
    status: Status
    reference: float
    tolerance: float
    measured: Estimate
    deviation: float
    resolved: bool
    message: str
    source: Source | None = field(default=None, repr=False)

    @property
    def passed(self) -> bool:
        return self.status == "pass"


def _source_from(data: Mapping[str, Any] | None, default: Source | None, where: str) -> Source | None:
    if data is None:
        return default
    if not isinstance(data, Mapping):
        raise ValueError(f"{where} is {data!r}; expected a table with run_id, photons, date, code_version")
    return Source.from_dict(data, where)


def load_tolerances(path: str | Path) -> dict[str, Tolerance]:
    """Read a tolerance file; ValueError naming the quantity and key for any bad entry.

    Examples
    --------
    >>> import tempfile, os
    >>> text = '''
    ... format = 1
    ... [source]
    ... run_id = "r1"
    ... photons = 1000000
    ... date = 2025-01-07
    ... code_version = "0.1.0"
    ... [quantities."s0[b=0.4611]"]
    ... reference = 8.0
    ... abs_tol = 0.5
    ... '''
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "tolerances.toml")
    ...     _ = open(p, "w").write(text)
    ...     tol = load_tolerances(p)
    >>> tol["s0[b=0.4611]"].tolerance, tol["s0[b=0.4611]"].source.date
    (0.5, '2025-01-07')
    """
    with open(path, "rb") as f:
        data = tomllib.load(f)
    version = data.get("format", FORMAT_VERSION)
    if version != FORMAT_VERSION:
        raise ValueError(f"{path}: format = {version!r} is not supported; expected {FORMAT_VERSION}")
    default = _source_from(data.get("source"), None, f"{path}: [source]")
    quantities = data.get("quantities", {})
    if not isinstance(quantities, Mapping):
        raise ValueError(f"{path}: 'quantities' is not a table")
    out: dict[str, Tolerance] = {}
    for name, entry in quantities.items():
        if not isinstance(entry, Mapping):
            raise ValueError(f"{path}: quantity {name!r} is not a table")
        if "reference" not in entry:
            raise ValueError(f"{path}: quantity {name!r} has no 'reference'")
        if "abs_tol" not in entry and "rel_tol" not in entry:
            raise ValueError(f"{path}: quantity {name!r} has neither 'abs_tol' nor 'rel_tol'")
        unknown = set(entry) - {"reference", "abs_tol", "rel_tol", "unit", "description", "source"}
        if unknown:
            raise ValueError(f"{path}: quantity {name!r} has unknown keys {sorted(unknown)}")
        source = _source_from(entry.get("source"), default, f"{path}: quantity {name!r} source")
        out[name] = Tolerance(
            name,
            entry["reference"],
            abs_tol=entry.get("abs_tol", 0.0),
            rel_tol=entry.get("rel_tol", 0.0),
            unit=str(entry.get("unit", "")),
            source=source,
            description=str(entry.get("description", "")),
        )
    return out


def write_tolerances(path: str | Path, tolerances: Mapping[str, Tolerance] | list[Tolerance]) -> None:
    """Write a tolerance file (``tomli-w``). A source shared by all quantities goes to ``[source]``.

    Examples
    --------
    >>> import tempfile, os
    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> tol = {"k[b=0.4611]": Tolerance("k[b=0.4611]", 0.667, abs_tol=0.03, source=src)}
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_tolerances(os.path.join(d, "t.toml"), tol)
    ...     load_tolerances(os.path.join(d, "t.toml")) == tol
    True
    """
    import tomli_w

    items = list(tolerances.values()) if isinstance(tolerances, Mapping) else list(tolerances)
    sources = {t.source for t in items}
    shared = sources.pop() if len(sources) == 1 else None
    data: dict[str, Any] = {"format": FORMAT_VERSION}
    if shared is not None:
        data["source"] = shared.to_dict()
    data["quantities"] = {t.name: t.to_dict(with_source=shared is None) for t in items}
    Path(path).write_text(tomli_w.dumps(data), encoding="utf-8")


def _base(name: str) -> str:
    return name.split("[", 1)[0]


def tolerances_from_measured(
    measured: Mapping[str, Estimate | float],
    *,
    source: Source,
    abs_tol: float | Mapping[str, float] = 0.0,
    rel_tol: float | Mapping[str, float] = 0.0,
    interval_factor: float = 0.0,
    units: Mapping[str, str] | None = None,
) -> dict[str, Tolerance]:
    """Tolerances that take a reference run's measurements as the references.

    Parameters
    ----------
    measured : mapping
        Quantity name -> Estimate (or float) from the reference run; all must be finite.
    source : Source
        Provenance of the reference run.
    abs_tol, rel_tol : float or mapping
        Tolerances, either one for all or per base name (``"s0"``, ``"k"``, ``"fwhm"``, ...; missing
        base names get 0).
    interval_factor : float
        If > 0, ``abs_tol`` is raised to at least ``interval_factor`` times the reference's interval
        half-width (so a tolerance is never tighter than the reference run can resolve).
    units : mapping, optional
        Units per base name (default :data:`DEFAULT_UNITS`).

    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> t = tolerances_from_measured({"s0[b=0.4611]": Estimate(8.1, 7.7, 8.5)}, source=src, interval_factor=2)
    >>> round(t["s0[b=0.4611]"].tolerance, 3), t["s0[b=0.4611]"].unit
    (0.8, 'mean free paths')
    """
    unit_map = dict(DEFAULT_UNITS if units is None else units)

    def pick(spec: float | Mapping[str, float], base: str) -> float:
        return float(spec.get(base, 0.0)) if isinstance(spec, Mapping) else float(spec)

    out: dict[str, Tolerance] = {}
    for name, value in measured.items():
        est = as_estimate(value)
        if not est.ok:
            raise ValueError(
                f"quantity {name!r} is NaN in the reference run ({est.reason}); cannot be a reference"
            )
        base = _base(name)
        a = pick(abs_tol, base)
        if interval_factor > 0 and est.has_interval:
            a = max(a, interval_factor * est.half_width)
        out[name] = Tolerance(
            name,
            est.value,
            abs_tol=a,
            rel_tol=pick(rel_tol, base),
            unit=unit_map.get(base, ""),
            source=source,
        )
    return out


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def check(
    measured: Mapping[str, Estimate | float], tolerances: Mapping[str, Tolerance] | str | Path
) -> list[CheckResult]:
    """Check measured quantities against tolerances; one result per quantity on either side.

    Parameters
    ----------
    measured : mapping
        Quantity name -> :class:`Estimate` (or float).
    tolerances : mapping or path
        From :func:`load_tolerances` (or the path of a tolerance file).

    Returns
    -------
    list of CheckResult
        In the tolerances' order, then the unreferenced quantities in the measured order.

    Examples
    --------
    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> tol = {"s0[b=0.4611]": Tolerance("s0[b=0.4611]", 8.0, abs_tol=0.5, source=src)}
    >>> [r.status for r in check({"s0[b=0.4611]": Estimate(8.2, 7.9, 8.5)}, tol)]
    ['pass']
    >>> r = check({"s0[b=0.4611]": 9.0}, tol)[0]
    >>> r.passed, r.message.split(":")[0]
    (False, 'REGRESSION s0[b=0.4611]')
    >>> check({}, tol)[0].status
    'missing'
    """
    if isinstance(tolerances, (str, Path)):
        tolerances = load_tolerances(tolerances)
    results: list[CheckResult] = []
    for name, tol in tolerances.items():
        ref, allowed = tol.reference, tol.tolerance
        unit = f" {tol.unit}" if tol.unit and tol.unit != "1" else ""
        where = tol.source.describe() if tol.source else "unknown source"
        if name not in measured:
            results.append(
                CheckResult(
                    name,
                    "missing",
                    ref,
                    allowed,
                    Estimate.failed("not measured"),
                    math.nan,
                    False,
                    f"MISSING {name}: in the tolerances (reference {_fmt(ref)}{unit}, {where}) "
                    "but not measured",
                    tol.source,
                )
            )
            continue
        est = as_estimate(measured[name])
        if not est.ok:
            results.append(
                CheckResult(
                    name,
                    "nan",
                    ref,
                    allowed,
                    est,
                    math.nan,
                    False,
                    f"FAILED {name}: measured NaN ({est.reason or 'no reason given'}); "
                    f"reference {_fmt(ref)}{unit}",
                    tol.source,
                )
            )
            continue
        dev = est.value - ref
        resolved = not est.has_interval or est.half_width <= allowed
        shown = f"{_fmt(est.value)}{unit}" + (
            f" [{_fmt(est.low)}, {_fmt(est.high)}] ({est.level:.0%} {est.method})" if est.has_interval else ""
        )
        noisy = (
            ""
            if resolved
            else f"; note: the measured interval half-width {_fmt(est.half_width)} exceeds the tolerance, "
            "the run is too noisy to resolve it"
        )
        if abs(dev) <= allowed:
            status: Status = "pass"
            message = (
                f"ok {name}: {shown} is within {_fmt(allowed)} of reference {_fmt(ref)} "
                f"(deviation {dev:+.3g}){noisy}"
            )
        else:
            status = "fail"
            message = (
                f"REGRESSION {name}: {shown} differs from reference {_fmt(ref)}{unit} by {dev:+.3g}, "
                f"beyond the tolerance {_fmt(allowed)} (reference from {where}){noisy}"
            )
        results.append(CheckResult(name, status, ref, allowed, est, dev, resolved, message, tol.source))
    for name, value in measured.items():
        if name in tolerances:
            continue
        est = as_estimate(value)
        results.append(
            CheckResult(
                name,
                "unreferenced",
                math.nan,
                math.nan,
                est,
                math.nan,
                True,
                f"UNREFERENCED {name}: measured {est:.6g} but the tolerances have no reference for it",
            )
        )
    return results


def all_passed(results: list[CheckResult], *, allow_unreferenced: bool = False) -> bool:
    """True when every result passed (optionally ignoring unreferenced quantities).

    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> tol = {"k[b=0.1]": Tolerance("k[b=0.1]", 0.667, abs_tol=0.03, source=src)}
    >>> all_passed(check({"k[b=0.1]": 0.66, "s0[b=0.1]": 8.0}, tol), allow_unreferenced=True)
    True
    """
    return all(r.passed or (allow_unreferenced and r.status == "unreferenced") for r in results)


def summarize(results: list[CheckResult]) -> str:
    """A count per status, then the message of every result that did not pass.

    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> tol = {"k[b=0.1]": Tolerance("k[b=0.1]", 0.667, abs_tol=0.03, source=src)}
    >>> print(summarize(check({"k[b=0.1]": 0.66}, tol)))
    1 checked: 1 pass
    """
    counts: dict[str, int] = {}
    for r in results:
        counts[r.status] = counts.get(r.status, 0) + 1
    head = f"{len(results)} checked: " + ", ".join(f"{n} {s}" for s, n in counts.items())
    return "\n".join([head, *(r.message for r in results if not r.passed)])
