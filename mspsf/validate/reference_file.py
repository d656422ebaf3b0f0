"""Reference files: the reference run's value and standard error of every checked quantity.

A reference file (TOML, format 2) holds, for every quantity the report checks, the value a
high-photon reference run measured, that value's standard error and its degrees of freedom (seed
batches - 1), the unit, and where it came from. The check itself is :mod:`mspsf.validate.regression`::

    format = 2

    [source]                      # default provenance for quantities without their own
    run_id = "20261215-160349-441a6f3a"
    photons = 30000000
    date = "2026-12-15"
    code_version = "0.1.0+g1234abcd5678"

    [quantities."s0_radial_slice[b=0.4611]"]
    reference = 6.22
    stderr = 0.028
    dof = 7
    unit = "mean free paths"

    [quantities."fwhm_slice[b=0.2,x=180]"]
    reference = 61.3
    stderr = 9.1
    dof = 7
    unit = "mm"
    informational = "unresolved at the quick default: predicted 95 % half-width 57 % of the value"

    [quantities."s0_slice[b=0.05]"]
    reference = nan               # NaN only with a reason
    stderr = nan
    dof = 7
    informational = "NaN in the reference run: fit range [200, 174] mm is empty"

An ``informational`` entry carries the reason it cannot be trusted (NaN in the reference, predicted or
found unresolved at the quick default, or failing calibration runs): it is reported with the outcome
it would have had and never fails the job. A quantity the reference could not measure is kept as an
informational NaN entry, never dropped.

Quantity names follow :func:`mspsf.validate.quantities.quantity_name`. Reading uses :mod:`tomllib`
(Python >= 3.11) or ``tomli`` (3.10); writing uses ``tomli-w``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mspsf.validate.estimate import Estimate, as_estimate, critical_value, t_quantile, welch_dof

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "CALIBRATION_MARGIN",
    "DEFAULT_UNITS",
    "FORMAT_VERSION",
    "MAX_SCATTER_RATIO",
    "RESOLUTION",
    "RESOLUTION_FLOORS",
    "RESOLUTION_MARGIN",
    "ReferenceEntry",
    "Source",
    "base_name",
    "calibration_warnings",
    "load_reference_file",
    "predicted_half_width",
    "predicted_unresolved",
    "reference_entries_from_measured",
    "resolution_limit",
    "stderr_of",
    "write_reference_file",
]

FORMAT_VERSION = 2
RESOLUTION = 0.10
"""A measured value is resolved when its interval's half-width is at most this share of the value..."""
RESOLUTION_FLOORS = {"missed_fraction": 0.01}
"""...or at most this absolute floor (the quantity's unit), for families whose values can approach 0."""
CALIBRATION_MARGIN = 1.2
"""An entry is informational when the widest half-width of its calibration runs exceeds
``resolution_limit / CALIBRATION_MARGIN`` (the widest of 20 runs is already the upper tail)."""
MAX_SCATTER_RATIO = 2.0
""":func:`calibration_warnings` names an entry whose calibration runs scatter by more than this many
times their standard errors (for honest errors the ratio over 20 runs lies within 0.6-1.4 in 98 % of
cases)."""
RESOLUTION_MARGIN = 1.7
"""``reference_entries_from_measured`` marks an entry informational when its predicted half-width at the
check's photon count exceeds ``resolution_limit / RESOLUTION_MARGIN``: a jackknife standard error over
8 batches scatters like ``sqrt(chi2_7 / 7)``, which exceeds 1.7 in 0.5 % of runs, so an entry predicted
resolved is seldom found unresolved by chance."""

DEFAULT_UNITS = {
    "s0": "mean free paths",
    "k": "1",
    "c_eff": "1/mm",
    "c_eff_over_c": "1",
    "fwhm": "mm",
    "rms_radius": "mm",
    "r50": "mm",
    "r90": "mm",
    "missed_fraction": "1",
}
"""Units by the first word of a quantity's base name (``"fwhm_core_radial_slice"`` -> ``"fwhm"``)."""

_KEYS = {"reference", "stderr", "dof", "unit", "description", "informational", "resolves_at", "source"}


def base_name(name: str) -> str:
    """The name without labels: ``"k_slice[b=0.2]"`` -> ``"k_slice"``."""
    return name.split("[", 1)[0]


def _family_key(name: str, table: Mapping[str, Any]) -> str | None:
    """The longest key of ``table`` that the base name equals or starts with (``key_``)."""
    base = base_name(name)
    keys = [k for k in table if base == k or base.startswith(f"{k}_")]
    return max(keys, key=len) if keys else None


def resolution_limit(name: str, value: float) -> float:
    """The largest interval half-width at which ``value`` of quantity ``name`` counts as resolved:
    ``max(RESOLUTION |value|, floor)`` with the family's floor from :data:`RESOLUTION_FLOORS` (0 if none).

    >>> resolution_limit("s0_slice[b=0.2]", 8.0), resolution_limit("missed_fraction[b=0.2,x=60]", 0.05)
    (0.8, 0.01)
    """
    key = _family_key(name, RESOLUTION_FLOORS)
    floor = RESOLUTION_FLOORS[key] if key else 0.0
    return max(RESOLUTION * abs(value), floor)


@dataclass(frozen=True)
class Source:
    """Where a reference value came from.

    Attributes
    ----------
    run_id : str
        Identifier of the reference run (e.g. its report folder or store key).
    photons : int
        Photons launched per b in the reference run (all batches together).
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
class ReferenceEntry:
    """The reference of one quantity: value, standard error, degrees of freedom, provenance.

    ``reference`` and ``stderr`` must be finite (``stderr >= 0``) unless ``informational`` gives the
    reason they are not.

    >>> src = Source("r1", 3 * 10**7, "2026-12-15", "0.1.0")
    >>> t = ReferenceEntry("k_radial_slice[b=0.4611]", 0.445, stderr=0.0025, dof=7, source=src)
    >>> t.checked, t.unit
    (True, '1')
    """

    name: str
    reference: float
    stderr: float
    dof: float
    unit: str = ""
    source: Source | None = None
    description: str = ""
    informational: str = ""
    resolves_at: int = 0
    """Photons per b from which an entry informational only because it is unresolved at fewer is
    checked (0: never)."""

    def __post_init__(self) -> None:
        for key in ("reference", "stderr", "dof"):
            value = getattr(self, key)
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"quantity {self.name!r}: {key} = {value!r} is not a number") from None
            object.__setattr__(self, key, number)
        if not self.informational:
            for key in ("reference", "stderr"):
                if not math.isfinite(getattr(self, key)):
                    raise ValueError(
                        f"quantity {self.name!r}: {key} = {getattr(self, key)!r} is not finite; a NaN "
                        "reference needs 'informational' with the reason"
                    )
        if self.stderr < 0:
            raise ValueError(f"quantity {self.name!r}: stderr = {self.stderr!r} is negative; expected >= 0")
        if not self.dof > 0:
            raise ValueError(f"quantity {self.name!r}: dof = {self.dof!r} is not valid; expected > 0")
        if not self.unit:
            key = _family_key(self.name, DEFAULT_UNITS)
            object.__setattr__(self, "unit", DEFAULT_UNITS[key] if key else "")
        count = self.resolves_at
        if isinstance(count, bool) or not (isinstance(count, int) and count >= 0):
            raise ValueError(
                f"quantity {self.name!r}: resolves_at = {count!r} is not valid; "
                "expected a photon count (an integer >= 0)"
            )
        if self.source is None:
            raise ValueError(f"quantity {self.name!r}: no source (run_id, photons, date, code_version) given")

    @property
    def checked(self) -> bool:
        """False for an informational entry (reported; compared only when both runs resolve it)."""
        return not self.informational

    def checked_at(self, photons: float | None) -> bool:
        """Whether a run of ``photons`` per b is checked against this entry: a checked entry always, an
        informational one from its ``resolves_at`` photons on."""
        return self.checked or bool(self.resolves_at and photons is not None and photons >= self.resolves_at)

    def to_dict(self, with_source: bool = True) -> dict[str, Any]:
        data: dict[str, Any] = {"reference": self.reference, "stderr": self.stderr, "dof": self.dof}
        for key in ("unit", "description", "informational", "resolves_at"):
            if getattr(self, key):
                data[key] = getattr(self, key)
        if with_source and self.source is not None:
            data["source"] = self.source.to_dict()
        return data


def _source_from(data: Mapping[str, Any] | None, default: Source | None, where: str) -> Source | None:
    if data is None:
        return default
    if not isinstance(data, Mapping):
        raise ValueError(f"{where} is {data!r}; expected a table with run_id, photons, date, code_version")
    return Source.from_dict(data, where)


def load_reference_file(path: str | Path) -> dict[str, ReferenceEntry]:
    """Read a reference file; ValueError naming the quantity and key for any bad entry.

    Examples
    --------
    >>> import tempfile, os
    >>> text = '''
    ... format = 2
    ... [source]
    ... run_id = "r1"
    ... photons = 30000000
    ... date = 2026-12-15
    ... code_version = "0.1.0"
    ... [quantities."s0_radial_slice[b=0.4611]"]
    ... reference = 6.22
    ... stderr = 0.028
    ... dof = 7
    ... '''
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "reference.toml")
    ...     _ = open(p, "w").write(text)
    ...     tol = load_reference_file(p)
    >>> tol["s0_radial_slice[b=0.4611]"].stderr, tol["s0_radial_slice[b=0.4611]"].source.date
    (0.028, '2026-12-15')
    """
    with open(path, "rb") as f:
        data = tomllib.load(f)
    version = data.get("format")
    if version != FORMAT_VERSION:
        raise ValueError(
            f"{path}: format = {version!r} is not supported; expected {FORMAT_VERSION} (reference values "
            "with their standard errors): make it again with `mspsf validate --update-reference`"
        )
    default = _source_from(data.get("source"), None, f"{path}: [source]")
    quantities = data.get("quantities", {})
    if not isinstance(quantities, Mapping):
        raise ValueError(f"{path}: 'quantities' is not a table")
    out: dict[str, ReferenceEntry] = {}
    for name, entry in quantities.items():
        if not isinstance(entry, Mapping):
            raise ValueError(f"{path}: quantity {name!r} is not a table")
        lacking = [key for key in ("reference", "stderr", "dof") if key not in entry]
        if lacking:
            raise ValueError(f"{path}: quantity {name!r} has no {', '.join(map(repr, lacking))}")
        unknown = set(entry) - _KEYS
        if unknown:
            raise ValueError(f"{path}: quantity {name!r} has unknown keys {sorted(unknown)}")
        out[name] = ReferenceEntry(
            name,
            entry["reference"],
            entry["stderr"],
            entry["dof"],
            unit=str(entry.get("unit", "")),
            source=_source_from(entry.get("source"), default, f"{path}: quantity {name!r} source"),
            description=str(entry.get("description", "")),
            informational=str(entry.get("informational", "")),
            resolves_at=entry.get("resolves_at", 0),
        )
    return out


def write_reference_file(
    path: str | Path, entries: Mapping[str, ReferenceEntry] | list[ReferenceEntry]
) -> None:
    """Write a reference file (``tomli-w``). A source shared by all quantities goes to ``[source]``.

    Examples
    --------
    >>> import tempfile, os
    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> tol = {"k[b=0.4611]": ReferenceEntry("k[b=0.4611]", 0.667, 0.01, 7, source=src)}
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_reference_file(os.path.join(d, "t.toml"), tol)
    ...     load_reference_file(os.path.join(d, "t.toml")) == tol
    True
    """
    import tomli_w

    items = list(entries.values()) if isinstance(entries, Mapping) else list(entries)
    sources = {t.source for t in items}
    shared = sources.pop() if len(sources) == 1 else None
    data: dict[str, Any] = {"format": FORMAT_VERSION}
    if shared is not None:
        data["source"] = shared.to_dict()
    data["quantities"] = {t.name: t.to_dict(with_source=shared is None) for t in items}
    Path(path).write_text(tomli_w.dumps(data), encoding="utf-8")


def stderr_of(estimate: Estimate, dof: float) -> float:
    """The estimate's standard error, else its half-width over the t quantile of its level."""
    if math.isfinite(estimate.stderr):
        return estimate.stderr
    if estimate.has_interval and math.isfinite(estimate.level):
        return estimate.half_width / t_quantile(estimate.level, dof)
    return math.nan


def _calibration_reason(
    name: str, reference: Estimate, runs: list[Estimate], photons: int
) -> tuple[str, int]:
    """Why the calibration runs (independent runs at the check's photon count) make an entry
    informational, or "" (the rules: see :func:`reference_entries_from_measured`), and the photons from
    which it is checked (0: never)."""
    k = len(runs)
    bad = sum(not (e.ok and e.has_interval) for e in runs)
    if bad:
        return f"NaN or no interval in {bad} of {k} calibration runs at {photons:.2g} photons", 0
    widest = max(e.half_width for e in runs)
    limit = resolution_limit(name, reference.value)
    if widest > limit / CALIBRATION_MARGIN:
        resolves_at = resolving_photons(photons, widest * CALIBRATION_MARGIN, limit)
        return (
            f"(nearly) unresolved at {photons:.2g} photons: the widest 95 % half-width of {k} calibration "
            f"runs is {widest:.3g}, the limit {limit:.3g} / {CALIBRATION_MARGIN:g}; checked from "
            f"{resolves_at:.2g} photons"
        ), resolves_at
    return "", 0


def calibration_warnings(
    references: Mapping[str, ReferenceEntry],
    calibration: Sequence[Mapping[str, Estimate]],
    *,
    dof: float,
) -> list[str]:
    """Reference entries whose calibration runs (standard errors at ``dof`` degrees of freedom) show
    a problem the check will meet, one line each: runs that scatter by more than
    :data:`MAX_SCATTER_RATIO` times their rms standard error (the interval undercovers), or whose mean
    differs from the reference beyond the Bonferroni critical value of the combined error (the value
    depends on the photon count). They stay checked: such an entry is a cause to find, not one to
    silence.

    >>> source = Source("r1", 10**7, "2026-12-21", "0")
    >>> ref = {"k[b=1]": ReferenceEntry("k[b=1]", 10.0, 0.08, 7, source=source)}
    >>> runs = [{"k[b=1]": Estimate(v, v - 0.2, v + 0.2, stderr=0.08)} for v in (10.0, 10.1, 12.0, 9.9)]
    >>> calibration_warnings(ref, runs, dof=7)[0][:40]
    'k[b=1]: its standard errors understate t'
    """
    lines = []
    k = len(calibration)
    for name, entry in references.items():
        runs = [as_estimate(run.get(name, Estimate.failed("not measured"))) for run in calibration]
        if k < 2 or not math.isfinite(entry.reference) or not all(e.ok and e.has_interval for e in runs):
            continue
        values = np.array([e.value for e in runs])
        spread = float(values.std(ddof=1))
        typical = float(np.sqrt(np.mean([stderr_of(e, dof) ** 2 for e in runs])))
        if spread > MAX_SCATTER_RATIO * typical:
            lines.append(
                f"{name}: its standard errors understate the scatter between runs: {k} calibration runs "
                f"scatter by {spread:.3g}, their standard errors are {typical:.3g}"
            )
            continue
        offset = float(values.mean()) - entry.reference
        se = math.hypot(spread / math.sqrt(k), entry.stderr)
        crit = critical_value(
            len(references), welch_dof(spread / math.sqrt(k), k - 1, entry.stderr, entry.dof)
        )
        if abs(offset) > crit * se:
            lines.append(
                f"{name}: its value depends on the photon count: the mean of {k} calibration runs is "
                f"{values.mean():.4g}, the reference {entry.reference:.4g} "
                f"({offset / se:+.1f} standard errors)"
            )
    return lines


def resolving_photons(photons: int, half_width: float, limit: float) -> int:
    """Photons per b at which a half-width of ``half_width`` at ``photons`` shrinks to ``limit``
    (half-widths fall as 1 / sqrt(photons)), rounded up to two significant digits.

    >>> resolving_photons(10**7, 2.0, 1.0)
    40000000
    """
    needed = photons * (half_width / limit) ** 2
    scale = 10 ** max(0, math.floor(math.log10(needed)) - 1)
    return int(math.ceil(needed / scale) * scale)


def predicted_half_width(
    stderr: float, dof: float, photons: float, at_photons: float, level: float = 0.95
) -> float:
    """The ``level`` interval half-width expected at ``at_photons`` photons of a quantity whose standard
    error is ``stderr`` at ``photons`` (``dof`` degrees of freedom): ``t stderr sqrt(photons /
    at_photons)``."""
    return t_quantile(level, dof) * stderr * math.sqrt(photons / at_photons)


def predicted_unresolved(references: Mapping[str, ReferenceEntry], photons: float) -> dict[str, float]:
    """The checked entries predicted unresolved at ``photons`` per b (their predicted 95 % half-width
    above :func:`resolution_limit`), each with the photons per b that would resolve it with
    :data:`RESOLUTION_MARGIN` to spare."""
    out = {}
    for name, tol in references.items():
        if not tol.checked or tol.source is None:
            continue
        limit = resolution_limit(name, tol.reference)
        if predicted_half_width(tol.stderr, tol.dof, tol.source.photons, photons) > limit:
            ratio = (
                predicted_half_width(tol.stderr, tol.dof, tol.source.photons, 1.0) * RESOLUTION_MARGIN / limit
            )
            out[name] = float(ratio**2)
    return out


def reference_entries_from_measured(
    measured: Mapping[str, Estimate | float],
    *,
    source: Source,
    dof: float,
    check_photons: int | None = None,
    calibration: Sequence[Mapping[str, Estimate]] = (),
    level: float = 0.95,
) -> dict[str, ReferenceEntry]:
    """Reference entries from a reference run's measurements, one per quantity, none dropped.

    Parameters
    ----------
    measured : mapping
        Quantity name -> Estimate from the reference run (``stderr`` from its batches).
    source : Source
        Provenance of the reference run (``source.photons`` photons per b).
    dof : float
        Degrees of freedom of the standard errors (seed batches - 1), of the reference and of the
        calibration runs.
    check_photons : int, optional
        The photon count per b of the runs the file will check (default ``source.photons``).
    calibration : sequence of mappings
        Independent runs at ``check_photons`` (other seeds than the reference's and than any run the
        file is then shown to pass), each ``{name: Estimate}``; at least 2 to be used.

    An entry is informational, with the reason, when

    * it is NaN, or has no standard error, in the reference run;
    * its predicted ``level`` half-width at ``check_photons``, ``t stderr sqrt(photons /
      check_photons)``, exceeds ``resolution_limit / RESOLUTION_MARGIN``;
    * with calibration runs: one of them has it NaN or without an interval; or their widest half-width
      exceeds ``resolution_limit / CALIBRATION_MARGIN`` (checked from the photons that shrink it
      below the limit).

    Nothing else makes an entry informational: what else the calibration runs show
    (:func:`calibration_warnings`) or fail (:func:`mspsf.validate.regression.calibration_failures`)
    is reported, never silenced.

    >>> src = Source("r1", 3 * 10**7, "2026-12-15", "0.1.0")
    >>> t = reference_entries_from_measured({"s0[b=0.2]": Estimate(7.1, 7.0, 7.2, stderr=0.04),
    ...     "k[b=0.2]": Estimate(0.7, 0.5, 0.9, stderr=0.08), "k[b=0.05]": Estimate.failed("empty")},
    ...     source=src, dof=7, check_photons=10**7)
    >>> [bool(e.informational) for e in t.values()], t["k[b=0.05]"].informational
    ([False, True, True], 'NaN in the reference run: empty')
    """
    check = source.photons if check_photons is None else int(check_photons)
    if not check > 0:
        raise ValueError(f"check_photons = {check_photons!r} is not valid; expected > 0")
    if len(calibration) == 1:
        raise ValueError("calibration has 1 run; give none or at least 2 (their scatter is compared)")
    out: dict[str, ReferenceEntry] = {}
    for name, value in measured.items():
        est = as_estimate(value)
        stderr = stderr_of(est, dof)
        reason, resolves_at = "", 0
        if not est.ok:
            reason = f"NaN in the reference run: {est.reason or 'no reason given'}"
        elif not math.isfinite(stderr):
            reason = f"no interval in the reference run: {est.reason or 'no reason given'}"
        elif (half := predicted_half_width(stderr, dof, source.photons, check, level)) > resolution_limit(
            name, est.value
        ) / RESOLUTION_MARGIN:
            limit = resolution_limit(name, est.value)
            resolves_at = resolving_photons(check, half * RESOLUTION_MARGIN, limit)
            reason = (
                f"may be unresolved at {check:.2g} photons: predicted {level:.0%} half-width "
                f"{half:.3g}, above the limit {limit:.3g} / {RESOLUTION_MARGIN:g}; checked from "
                f"{resolves_at:.2g} photons"
            )
        elif calibration:
            runs = [as_estimate(run.get(name, Estimate.failed("not measured"))) for run in calibration]
            reason, resolves_at = _calibration_reason(name, est, runs, check)
        out[name] = ReferenceEntry(
            name, est.value, stderr, dof, source=source, informational=reason, resolves_at=resolves_at
        )
    return out
