"""Reference files (TOML, format 2): per quantity, the reference run's value, standard error, provenance.

Each ``[quantities."<name>"]`` has ``reference``, ``stderr``, ``dof`` (seed batches - 1), optional ``unit``,
``description``, ``informational`` (why it never fails; required with a NaN) and ``resolves_at`` (photons
per b from which it is checked); ``[source]`` is the default provenance. Making a file:
:mod:`mspsf.validate.reference_making`; the check: :mod:`mspsf.validate.regression`; an example:
``docs/estimators.md``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mspsf.validate.estimate import Estimate, t_quantile

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "DEFAULT_UNITS",
    "FORMAT_VERSION",
    "RESOLUTION",
    "RESOLUTION_FLOORS",
    "RESOLUTION_MARGIN",
    "ReferenceEntry",
    "Source",
    "base_name",
    "load_reference_file",
    "predicted_half_width",
    "predicted_unresolved",
    "resolution_limit",
    "stderr_of",
]

FORMAT_VERSION = 2
RESOLUTION = 0.10
"""A value is resolved when its interval's half-width is at most this share of it..."""
RESOLUTION_FLOORS = {"missed_fraction": 0.01}
"""...or at most this floor (the quantity's unit), for families whose values can approach 0."""
RESOLUTION_MARGIN = 1.7
"""An entry is made informational when its predicted half-width exceeds ``resolution_limit / this``."""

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
    """Largest half-width at which ``value`` counts as resolved: ``max(RESOLUTION |value|, family floor)``.

    >>> resolution_limit("s0_slice[b=0.2]", 8.0), resolution_limit("missed_fraction[b=0.2,x=60]", 0.05)
    (0.8, 0.01)
    """
    key = _family_key(name, RESOLUTION_FLOORS)
    floor = RESOLUTION_FLOORS[key] if key else 0.0
    return max(RESOLUTION * abs(value), floor)


@dataclass(frozen=True)
class Source:
    """Where a reference value came from: ``run_id`` (report folder or store key), ``photons`` per b (all
    batches), ISO ``date``, :func:`mspsf.version.code_version`, a free ``note``. ValueError for an empty
    ``run_id`` or photons that are not an integer >= 0."""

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
    """One quantity's reference value, standard error (its unit), dof and ``source``; ValueError unless
    ``reference`` and ``stderr >= 0`` are finite (or ``informational`` says why not), ``dof > 0``.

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
    """Photons per b from which an entry informational as unresolved is checked (0: never)."""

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
        """False for an informational entry."""
        return not self.informational

    def checked_at(self, photons: float | None) -> bool:
        """Whether a run of ``photons`` per b is checked against it (informational: from ``resolves_at``)."""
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

    >>> import os, tempfile
    >>> text = '''format = 2
    ... source = {run_id = "r1", photons = 30000000, date = 2026-12-15, code_version = "0.1.0"}
    ... quantities."s0_radial_slice[b=0.4611]" = {reference = 6.22, stderr = 0.028, dof = 7}'''
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = open(os.path.join(d, "reference.toml"), "w").write(text)
    ...     tol = load_reference_file(os.path.join(d, "reference.toml"))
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


def stderr_of(estimate: Estimate, dof: float) -> float:
    """The estimate's standard error, else its half-width over the t quantile of its level."""
    if math.isfinite(estimate.stderr):
        return estimate.stderr
    if estimate.has_interval and math.isfinite(estimate.level):
        return estimate.half_width / t_quantile(estimate.level, dof)
    return math.nan


def predicted_half_width(
    stderr: float, dof: float, photons: float, at_photons: float, level: float = 0.95
) -> float:
    """Expected ``level`` half-width at ``at_photons`` of a standard error ``stderr`` at ``photons``:
    ``t stderr sqrt(photons / at_photons)``."""
    return t_quantile(level, dof) * stderr * math.sqrt(photons / at_photons)


def predicted_unresolved(references: Mapping[str, ReferenceEntry], photons: float) -> dict[str, float]:
    """Checked entries whose predicted 95 % half-width at ``photons`` per b exceeds the limit, each with
    the photons per b that resolve it with :data:`RESOLUTION_MARGIN` to spare."""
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
