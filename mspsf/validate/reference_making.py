"""Making a reference file from a reference run and its calibration runs (``--update-reference``).

:func:`reference_entries_from_measured` makes the entries; :func:`calibration_warnings` and
:func:`calibration_failures` report what the calibration runs show, silencing nothing;
:func:`write_reference_file` writes them. The rules: ``docs/validation.md`` (the reference file).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mspsf.validate.estimate import Estimate, as_estimate, critical_value, welch_dof
from mspsf.validate.reference_file import (
    FORMAT_VERSION,
    RESOLUTION_MARGIN,
    ReferenceEntry,
    Source,
    predicted_half_width,
    resolution_limit,
    stderr_of,
)
from mspsf.validate.regression import FAMILY_WISE_ALPHA, check

__all__ = [
    "CALIBRATION_MARGIN",
    "MAX_SCATTER_RATIO",
    "calibration_failures",
    "calibration_warnings",
    "reference_entries_from_measured",
    "resolving_photons",
    "write_reference_file",
]

CALIBRATION_MARGIN = 1.2
"""Informational when the calibration runs' widest half-width exceeds ``resolution_limit / this``."""
MAX_SCATTER_RATIO = 2.0
""":func:`calibration_warnings` names an entry whose runs scatter by more than this times their errors."""


def write_reference_file(
    path: str | Path, entries: Mapping[str, ReferenceEntry] | list[ReferenceEntry]
) -> None:
    """Write a reference file (``tomli-w``); a source shared by all quantities goes to ``[source]``.

    >>> import tempfile, os
    >>> from mspsf.validate.reference_file import load_reference_file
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


def resolving_photons(photons: int, half_width: float, limit: float) -> int:
    """Photons per b at which ``half_width`` at ``photons`` shrinks to ``limit`` (as 1 / sqrt(photons)),
    rounded up to two significant digits.

    >>> resolving_photons(10**7, 2.0, 1.0)
    40000000
    """
    needed = photons * (half_width / limit) ** 2
    scale = 10 ** max(0, math.floor(math.log10(needed)) - 1)
    return int(math.ceil(needed / scale) * scale)


def _calibration_reason(
    name: str, reference: Estimate, runs: list[Estimate], photons: int
) -> tuple[str, int]:
    """Why the calibration runs make an entry informational (or ""), and its ``resolves_at`` (0: never)."""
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
    """One line per entry whose calibration runs (errors at ``dof``) scatter over :data:`MAX_SCATTER_RATIO`
    times their rms standard error, or whose mean is off the reference; such entries stay checked.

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


def reference_entries_from_measured(
    measured: Mapping[str, Estimate | float],
    *,
    source: Source,
    dof: float,
    check_photons: int | None = None,
    calibration: Sequence[Mapping[str, Estimate]] = (),
    level: float = 0.95,
) -> dict[str, ReferenceEntry]:
    """Reference entries from a reference run's ``measured`` estimates, one per quantity, none dropped.

    ``source.photons`` per b; ``dof``: seed batches - 1 of the reference and calibration runs;
    ``check_photons`` (> 0, default ``source.photons``) the runs the file will check; ``calibration``: no
    or at least 2 independent runs at ``check_photons`` (ValueError for 1). Informational, with the reason:
    NaN or no standard error in the reference; a predicted ``level`` half-width at ``check_photons``
    above ``resolution_limit / RESOLUTION_MARGIN``; a calibration run NaN or without an interval, or
    their widest half-width above ``resolution_limit / CALIBRATION_MARGIN``. Nothing else.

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


def calibration_failures(
    references: Mapping[str, ReferenceEntry],
    calibration: list[Mapping[str, Estimate]],
    *,
    run_dof: float,
    photons: int,
    alpha: float = FAMILY_WISE_ALPHA,
) -> list[list[str]]:
    """What fails :func:`check` in each calibration run, one list of ``"name (+5.1 sigma)"`` per run
    (the new file's false alarms, which ``--update-reference`` prints).

    >>> src = Source("r1", 3 * 10**7, "2026-12-15", "0.1.0")
    >>> tol = {"k[b=1]": ReferenceEntry("k[b=1]", 0.5, 0.001, 7, source=src)}
    >>> runs = [{"k[b=1]": Estimate(v, v - 0.01, v + 0.01, stderr=0.004)} for v in (0.5, 0.7)]
    >>> calibration_failures(tol, runs, run_dof=7, photons=10**7)
    [[], ['k[b=1] (+48.5 sigma)']]
    """
    out = []
    for run in calibration:
        failed = []
        for result in check(run, references, run_dof=run_dof, photons=photons, alpha=alpha):
            if result.name in references and not result.passed:
                shown = f"{result.score:+.1f} sigma" if math.isfinite(result.score) else result.status
                failed.append(f"{result.name} ({shown})")
        out.append(failed)
    return out
