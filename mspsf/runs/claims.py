"""The paper's claims judged against the measurements: findings for the report, never a job failure.

One row per claim (s0, k, c_eff / c, the model FWHM) and per choice of estimator, filter or fit range,
the default first: the measured value with its 95 % interval, the definition and its :func:`verdict`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import xarray as xr

from mspsf import model
from mspsf import validate as va
from mspsf.model.paper_values import PAPER_VALUES
from mspsf.validate.quantities import is_default

__all__ = [
    "CLAIM_RESOLUTION",
    "claims_rows",
    "compact_rows",
    "interval_text",
    "verdict",
]

CLAIM_RESOLUTION = 0.10
"""Largest interval half-width, as a share of the paper's value, at which a claim is judged."""
DECADES = (1.0, 2.0, 3.0)
"""c_eff's alternative fit ranges, decades of the axial signal below its first bin."""


def verdict(estimate: va.Estimate, claimed: float) -> str:
    """``"consistent"``, ``"inconsistent"`` or ``"unresolved: <why>"`` for ``claimed`` against ``estimate``;
    unresolved also for a half-width above :data:`CLAIM_RESOLUTION` of the paper's value (measured's if 0).

    >>> verdict(va.Estimate(0.7, 0.68, 0.72), 2 / 3)
    'inconsistent'
    >>> verdict(va.Estimate(8.2, 7.9, 8.5), 8.0)
    'consistent'
    >>> print(verdict(va.Estimate(-10.5, -101.5, 80.6), 8.0))
    unresolved: interval +-91 is wider than 0.8 (10% of the paper's 8)
    """
    if not estimate.ok:
        return f"unresolved: {estimate.reason or 'no value'}"
    if not estimate.has_interval:
        return f"unresolved: no interval ({estimate.reason or 'not computed'})"
    scale, of = (abs(claimed), "the paper's") if claimed != 0 else (abs(estimate.value), "the measured")
    limit = CLAIM_RESOLUTION * scale
    if not estimate.half_width <= limit:
        value = f"{claimed:.3g}" if claimed != 0 else f"{estimate.value:.3g}"
        return (
            f"unresolved: interval +-{estimate.half_width:.2g} is wider than {limit:.2g} "
            f"({CLAIM_RESOLUTION:.0%} of {of} {value})"
        )
    return "consistent" if estimate.low <= claimed <= estimate.high else "inconsistent"


def _row(claim: str, claimed: float, definition: str, estimate: va.Estimate, **where: Any) -> dict:
    return {
        "claim": claim,
        **where,
        "paper": claimed,
        "measured": estimate.value,
        "low": estimate.low,
        "high": estimate.high,
        "verdict": verdict(estimate, claimed),
        "definition": definition,
    }


def _sensitivity_estimate(row: dict, name: str) -> va.Estimate:
    return va.Estimate(
        row[f"{name} [mfp]" if name == "s0" else name], row[f"{name} low"], row[f"{name} high"]
    )


def _fit_rows(b: float, measured: dict[str, va.Estimate], sensitivity: list[dict]) -> list[dict]:
    rows = []
    for name, claim in (("s0", "s0 = 8 mean free paths"), ("k", "k = 2/3")):
        claimed = PAPER_VALUES[name]
        variants = [
            (f"{name}_radial_slice", "radial estimator, first collisions out, core FWHM, 5 deg (default)"),
            (f"{name}_slice", "slab |y| < 2 mm, every order, naive FWHM, 5 deg (the paper's literal one)"),
            (f"{name}_radial_fluence", "radial scattered fluence (no direction filter), core FWHM"),
        ]
        for key, definition in variants:
            estimate = measured.get(va.quantity_name(key, b=b))
            if estimate is not None:
                rows.append(_row(claim, claimed, definition, estimate, **{"b [1/mm]": b}))
        for row in sensitivity:
            if row["b [1/mm]"] == b and row["setting"] == "max_angle [deg]" and row["value"] != "5":
                definition = f"slab, naive FWHM, direction filter {row['value']} deg"
                rows.append(
                    _row(claim, claimed, definition, _sensitivity_estimate(row, name), **{"b [1/mm]": b})
                )
    return rows


def _attenuation_rows(
    config: Any, main: xr.Dataset, measured: dict[str, va.Estimate], b: float
) -> list[dict]:
    claim, claimed = "c_eff / c about 0.45 (densest medium)", PAPER_VALUES["c_eff_over_c"]
    where = {"b [1/mm]": b}
    rows = [
        _row(
            claim,
            claimed,
            "axial energy density, unweighted log-linear fit over 3 to 23 mean free paths (default)",
            measured[va.quantity_name("c_eff_over_c", b=b)],
            **where,
            **_range_columns(va.scene_fit_range(config.absorption + b, config.length)),
        )
    ]
    first = float(main["x"].values[0])
    for decades in DECADES:
        options = dataclasses.replace(config.slab_options(), decades=decades)
        fit = va.attenuation_from_dataset(main, fit_range=(first, None), options=options)
        estimate = fit.ratio_interval if fit.ratio_interval.has_interval else fit.ratio
        lo, hi = fit.fit_range
        definition = f"the same fit over the first {decades:g} decade(s) of the signal, {lo:.3g}-{hi:.3g} mm"
        rows.append(_row(claim, claimed, definition, estimate, **where, **_range_columns(fit.fit_range)))
    return rows


def _range_columns(fit_range: tuple[float, float]) -> dict[str, float]:
    """The fit range of a c_eff row as two columns (mm), for the claims figure."""
    return {"fit from [mm]": float(fit_range[0]), "fit to [mm]": float(fit_range[1])}


def _fwhm_rows(config: Any, measured: dict[str, va.Estimate], b: float) -> list[dict]:
    rows = []
    medium = config.medium(b)
    for x in config.check_distances:
        predicted = float(model.spread_fwhm(x, medium))
        claim = "model FWHM (eq. 1 x 2/3, shifted 8/b)"
        where = {"b [1/mm]": b, "x [mm]": x}
        for key, definition in (
            ("fwhm_core_radial_slice", "radial estimator, first collisions out, core FWHM (default)"),
            ("fwhm_slice", "slab |y| < 2 mm, every order, naive FWHM"),
        ):
            estimate = measured.get(va.quantity_name(key, b=b, x=x))
            if estimate is not None:
                rows.append(_row(claim, predicted, definition, estimate, **where))
    return rows


def claims_rows(
    config: Any, runs: dict, measured: dict[str, va.Estimate], sensitivity: list[dict]
) -> list[dict]:
    """Every claim row of a run; ``config`` is its :class:`~mspsf.runs.validation.ValidationConfig`."""
    rows: list[dict] = []
    for b in config.scatterings:
        rows += _fit_rows(b, measured, sensitivity)
    densest = max(config.scatterings)
    rows += _attenuation_rows(config, runs[("main", densest, config.max_angle)], measured, densest)
    for b in config.scatterings:
        rows += _fwhm_rows(config, measured, b)
    return rows


def _decimals(half_width: float) -> int:
    """Decimals that show a 95 % half-width to two significant digits (0 to 6)."""
    if not half_width > 0:
        return 3
    return int(min(6, max(0, 1 - math.floor(math.log10(half_width)))))


def interval_text(row: dict) -> str:
    """A claim row's ``"value [low, high]"`` at its interval's precision (or says no interval, no value)."""
    value, low, high = row["measured"], row["low"], row["high"]
    if not math.isfinite(value):
        return "no value"
    if not (math.isfinite(low) and math.isfinite(high)):
        return f"{value:.3g} (no interval)"
    d = _decimals((high - low) / 2)
    return f"{value:.{d}f} [{low:.{d}f}, {high:.{d}f}]"


def _no_value_line(row: dict) -> str:
    return "no value: " + row["verdict"].removeprefix("unresolved: ")


def _fwhm_compact(claim: str, b: float, rows: list[dict]) -> dict:
    """One compact row for the model FWHM claim at one b, the distances joined with ``/``."""
    distances = " / ".join(f"{row['x [mm]']:g}" for row in rows)
    head = {"claim": f"{claim.split(' (')[0]} at x = {distances} mm", "b [1/mm]": f"{b:g}"}
    if not any(math.isfinite(row["measured"]) for row in rows):
        return head | {"line": "; ".join(f"x = {row['x [mm]']:g} mm: {_no_value_line(row)}" for row in rows)}
    return head | {
        "paper": " / ".join(f"{row['paper']:.3g}" for row in rows),
        "measured": " / ".join(interval_text(row) for row in rows),
        "verdict": " / ".join(row["verdict"].split(":")[0] for row in rows),
    }


def compact_rows(rows: list[dict]) -> list[dict]:
    """The report's first table: a text row per claim and b of the default rows (a ``line`` if no value).

    >>> row = {"claim": "k = 2/3", "b [1/mm]": 0.2, "paper": 2 / 3, "measured": 0.7075, "low": 0.6871,
    ...        "high": 0.7279, "verdict": "inconsistent", "definition": "radial (default)"}
    >>> compact_rows([row])[0]["measured"], compact_rows([{**row, "definition": "slab"}])
    ('0.708 [0.687, 0.728]', [])
    """
    defaults = [row for row in rows if is_default(row)]
    compact: list[dict] = []
    fwhm: dict[tuple[str, float], list[dict]] = {}
    for row in defaults:
        if "x [mm]" in row:
            fwhm.setdefault((row["claim"], row["b [1/mm]"]), []).append(row)
            continue
        head = {"claim": row["claim"], "b [1/mm]": f"{row['b [1/mm]']:g}"}
        if math.isfinite(row["measured"]):
            shown = {
                "paper": f"{row['paper']:.3g}",
                "measured": interval_text(row),
                "verdict": row["verdict"],
            }
            compact.append(head | shown)
        else:
            compact.append(head | {"line": _no_value_line(row)})
    claims = list(dict.fromkeys(row["claim"] for row in compact))
    compact.sort(key=lambda row: claims.index(row["claim"]))  # stable: each claim's b in order
    compact += [_fwhm_compact(claim, b, group) for (claim, b), group in fwhm.items()]
    return compact
