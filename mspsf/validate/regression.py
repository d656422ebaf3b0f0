"""The regression check: each quantity of this run against the reference file, within both runs' errors.

A quantity passes when ``|value - reference| <= t* sqrt(se_run^2 + se_ref^2)``, ``t*`` Bonferroni over the
entries checked at this run's photons at the Welch dof; a missing, unreferenced, NaN or unresolved one
fails; an informational entry never fails. The rule: ``docs/validation.md`` (the regression check).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from mspsf.validate.estimate import Estimate, as_estimate, critical_value, welch_dof
from mspsf.validate.reference_file import (
    ReferenceEntry,
    Source,
    load_reference_file,
    resolution_limit,
    stderr_of,
)

__all__ = [
    "FAILING",
    "FAMILY_WISE_ALPHA",
    "CheckResult",
    "all_passed",
    "check",
    "critical_value",
    "summarize",
    "welch_dof",
]

FAMILY_WISE_ALPHA = 0.05
"""Bound on the chance that any entry fails when nothing changed."""
Status = Literal["pass", "fail", "nan", "missing", "unreferenced", "unresolved", "informational"]
FAILING = ("fail", "nan", "missing", "unreferenced", "unresolved")
"""The statuses that fail the job."""


@dataclass(frozen=True)
class CheckResult:
    """One quantity's outcome. ``status``: :data:`FAILING` ones fail the job. ``reference`` (NaN when
    unreferenced) and ``measured`` (a NaN estimate when missing) in the quantity's unit; NaN when not
    compared: ``deviation`` (measured - reference), ``allowed`` (``t* sqrt(se_run^2 + se_ref^2)``, the
    largest passing ``|deviation|``), ``score`` (deviation over that root), ``critical`` (``t*``)."""

    name: str
    status: Status
    reference: float
    measured: Estimate
    deviation: float
    allowed: float
    score: float
    critical: float
    message: str
    informational: str = ""
    source: Source | None = field(default=None, repr=False)

    @property
    def passed(self) -> bool:
        """True unless the status fails the job."""
        return self.status not in FAILING


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _shown(est: Estimate, unit: str) -> str:
    unit = f" {unit}" if unit and unit != "1" else ""
    if not est.has_interval:
        return f"{_fmt(est.value)}{unit}"
    return f"{_fmt(est.value)}{unit} [{_fmt(est.low)}, {_fmt(est.high)}] ({est.level:.0%} {est.method})"


@dataclass(frozen=True)
class _Setting:
    """What all entries of one check share: Bonferroni count, run dof, alpha, photons as shown."""

    n_entries: int
    run_dof: float
    alpha: float
    photons: str


def _outcome(
    name: str, tol: ReferenceEntry, est: Estimate, setting: _Setting
) -> tuple[Status, str, tuple[float, ...]]:
    """Status, message and (deviation, allowed, score, critical) of one quantity, as if checked."""
    n_entries, run_dof, alpha, photons = setting.n_entries, setting.run_dof, setting.alpha, setting.photons
    if not est.ok:
        return "nan", f"FAILED {name}: measured NaN ({est.reason or 'no reason given'})", ()
    limit = resolution_limit(name, est.value)
    if not est.has_interval or est.half_width > limit:
        spread = f"half-width {_fmt(est.half_width)}" if est.has_interval else f"no interval ({est.reason})"
        what = f"{_shown(est, tol.unit)}: {spread} against the limit {_fmt(limit)} (10 % of value or floor)"
        return (
            "unresolved",
            f"UNRESOLVED {name} at {photons}: {what}; run more photons, or mark it informational (with the "
            "reason) in the reference file",
            (),
        )
    if not math.isfinite(tol.reference):
        return "informational", f"informational {name}: {_shown(est, tol.unit)}, no reference", ()
    se_run = stderr_of(est, run_dof)
    combined = math.hypot(se_run, tol.stderr)
    crit = critical_value(n_entries, welch_dof(se_run, run_dof, tol.stderr, tol.dof), alpha)
    dev = est.value - tol.reference
    score = dev / combined if combined > 0 else (0.0 if dev == 0 else math.copysign(math.inf, dev))
    numbers = (dev, crit * combined, score, crit)
    ref = f"reference {_fmt(tol.reference)} +- {_fmt(tol.stderr)}"
    if abs(dev) <= crit * combined:
        return "pass", f"ok {name}: {_shown(est, tol.unit)}, {ref}, {score:+.2f} sigma", numbers
    where = tol.source.describe() if tol.source else "unknown source"
    return (
        "fail",
        f"REGRESSION {name}: {_shown(est, tol.unit)} differs from the {ref} (standard error; {where}) by "
        f"{dev:+.3g}, {score:+.2f} combined standard errors, beyond the critical {crit:.2f} ({alpha:.0%} "
        f"family-wise over {n_entries} entries)",
        numbers,
    )


def _one(name: str, tol: ReferenceEntry, est: Estimate, setting: _Setting, checked: bool) -> CheckResult:
    """Check one quantity against its entry; one not ``checked`` is ``"informational"``."""
    status, message, numbers = _outcome(name, tol, est, setting)
    if not checked:
        detail = message.split(": ", 1)[1]
        message = f"informational {name} ({status}): {detail} (informational: {tol.informational})"
        status = "informational"
    dev, allowed, score, crit = numbers or (math.nan,) * 4
    return CheckResult(
        name, status, tol.reference, est, dev, allowed, score, crit, message, tol.informational, tol.source
    )


def check(
    measured: Mapping[str, Estimate | float],
    references: Mapping[str, ReferenceEntry] | str | Path,
    *,
    run_dof: float,
    photons: int | None = None,
    alpha: float = FAMILY_WISE_ALPHA,
) -> list[CheckResult]:
    """Check ``measured`` (name -> Estimate) against the reference entries (or the file's path).

    ``run_dof``: seed batches - 1 (ValueError unless > 0); ``photons`` per b picks the informational entries
    checked (``resolves_at``). One result per quantity: the file's order, then the unreferenced ones.

    >>> src = Source("r1", 3 * 10**7, "2026-12-15", "0.1.0")
    >>> tol = {"s0[b=0.4611]": ReferenceEntry("s0[b=0.4611]", 6.2, 0.03, 7, source=src)}
    >>> [r.status for r in check({"s0[b=0.4611]": Estimate(6.25, 6.1, 6.4, stderr=0.06)}, tol, run_dof=7)]
    ['pass']
    >>> r = check({"s0[b=0.4611]": Estimate(6.8, 6.65, 6.95, stderr=0.06)}, tol, run_dof=7)[0]
    >>> r.status, r.message.split(":")[0]
    ('fail', 'REGRESSION s0[b=0.4611]')
    >>> [r.status for r in check({"s0[b=0.4611]": Estimate(6.2)}, tol, run_dof=7)]
    ['unresolved']
    >>> [r.status for r in check({"k[b=0.2]": 0.7}, tol, run_dof=7)]
    ['missing', 'unreferenced']
    """
    if isinstance(references, (str, Path)):
        references = load_reference_file(references)
    if not run_dof > 0:
        raise ValueError(f"run_dof = {run_dof!r} is not valid; expected > 0 (seed batches - 1)")
    shown_photons = "this photon count" if photons is None else f"{photons:.3g} photons"
    n_entries = max(1, sum(tol.checked_at(photons) for tol in references.values()))
    setting = _Setting(n_entries, run_dof, alpha, shown_photons)
    results: list[CheckResult] = []
    nan = math.nan
    for name, tol in references.items():
        if name not in measured:
            results.append(
                CheckResult(
                    name,
                    "missing",
                    tol.reference,
                    Estimate.failed("not measured"),
                    nan,
                    nan,
                    nan,
                    nan,
                    f"MISSING {name}: in the reference file but not measured by this run",
                    tol.informational,
                    tol.source,
                )
            )
            continue
        results.append(_one(name, tol, as_estimate(measured[name]), setting, checked=tol.checked_at(photons)))
    for name, value in measured.items():
        if name in references:
            continue
        est = as_estimate(value)
        results.append(
            CheckResult(
                name,
                "unreferenced",
                nan,
                est,
                nan,
                nan,
                nan,
                nan,
                f"UNREFERENCED {name}: measured {est:.6g} but the reference file has no entry for it; make "
                "the reference again (mspsf validate --update-reference)",
            )
        )
    return results


def all_passed(results: list[CheckResult]) -> bool:
    """True when no result has a failing status.

    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> tol = {"k[b=0.1]": ReferenceEntry("k[b=0.1]", 0.667, 0.01, 7, source=src)}
    >>> all_passed(check({"k[b=0.1]": Estimate(0.66, 0.64, 0.68, stderr=0.01)}, tol, run_dof=7))
    True
    """
    return all(r.passed for r in results)


def summarize(results: list[CheckResult]) -> str:
    """A count per status, then the message of every result that failed.

    >>> src = Source("r1", 10**6, "2025-01-07", "0.1.0")
    >>> tol = {"k[b=0.1]": ReferenceEntry("k[b=0.1]", 0.667, 0.01, 7, source=src)}
    >>> print(summarize(check({"k[b=0.1]": Estimate(0.66, 0.64, 0.68, stderr=0.01)}, tol, run_dof=7)))
    1 checked: 1 pass
    """
    counts: dict[str, int] = {}
    for r in results:
        counts[r.status] = counts.get(r.status, 0) + 1
    head = f"{len(results)} checked: " + ", ".join(f"{n} {s}" for s, n in counts.items())
    return "\n".join([head, *(r.message for r in results if not r.passed)])
