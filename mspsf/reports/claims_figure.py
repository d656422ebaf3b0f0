"""The paper's claims at a glance: s0, k and c_eff / c with their 95 % intervals, from the claim rows.

Drawn from the rows of :func:`mspsf.runs.claims.claims_rows` alone (plain dicts, as stored in
``summary.json``; no simulation): s0 (mean free paths) and k against b (1/mm, log axis) for the default
estimator, and c_eff / c of the densest medium against the distances its fits span (mm): each fit a
horizontal bar over its fit range at its value. Every point carries its 95 % interval and is coloured by
its verdict; the paper's values (s0 = 8, k = 2/3, c_eff / c = 0.45) are dashed lines. A b without a value
is named in its panel with the reason's start.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import NullLocator

from mspsf.model.paper_values import PAPER_VALUES
from mspsf.validate.quantities import is_default

VERDICT_COLOURS = {"consistent": "tab:green", "inconsistent": "tab:red", "unresolved": "0.5"}
"""Marker colour of each verdict (its word before the colon)."""
TITLE = "The paper's claims against the measurements"
CAPTION = (
    "s0 and k of the default estimator (radial tally, first collisions out, core FWHM, fitted from 10/b) "
    "against b, and c_eff / c of the densest medium against the range of its log-linear fit (the default "
    "3 to 23 mean free paths and the first 1, 2, 3 decades of the axial signal), each with its 95 % "
    "interval over the seed batches (delete-one jackknife) and coloured by its verdict; dashed: the "
    "paper's values. From the claim rows of summary.json."
)


def _colour(row: dict) -> str:
    return VERDICT_COLOURS[row["verdict"].split(":")[0]]


def _errorbar(ax: plt.Axes, x: float, row: dict, marker: str = "o") -> None:
    low, high = row["low"], row["high"]
    yerr = [[row["measured"] - low], [high - row["measured"]]] if math.isfinite(low + high) else None
    ax.errorbar(x, row["measured"], yerr=yerr, ls="", marker=marker, color=_colour(row), capsize=4)


def _against_b(ax: plt.Axes, rows: list[dict], name: str, label: str) -> None:
    """One claim's default rows against b, the paper's value as a line; a b without a value is named
    under the axis."""
    shown = [row for row in rows if math.isfinite(row["measured"])]
    for row in shown:
        _errorbar(ax, row["b [1/mm]"], row)
    ax.axhline(PAPER_VALUES[name], color="k", ls="--", lw=1)
    ax.set_xscale("log")
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticks([row["b [1/mm]"] for row in shown], [f"{row['b [1/mm]']:g}" for row in shown])
    missing = ", ".join(f"{row['b [1/mm]']:g}" for row in rows if row not in shown)
    ax.set_xlabel("b [1/mm]" + (f" (no value at b = {missing})" if missing else ""))
    ax.set_ylabel(label)
    ax.set_title(f"{label} against b")


def _attenuation_panel(ax: plt.Axes, rows: list[dict]) -> None:
    """c_eff / c of each fit at the middle of its range, the range as a horizontal bar."""
    ranged = [row for row in rows if "fit from [mm]" in row and math.isfinite(row["measured"])]
    for row in ranged:
        start, end = row["fit from [mm]"], row["fit to [mm]"]
        width = 4 if is_default(row) else 1.5
        ax.hlines(row["measured"], start, end, color=_colour(row), lw=width, gid="fit range")
        _errorbar(ax, (start + end) / 2, row, marker="s" if is_default(row) else "o")
    ax.axhline(PAPER_VALUES["c_eff_over_c"], color="k", ls="--", lw=1)
    b = f"b = {rows[0]['b [1/mm]']:g} /mm" if rows else "no row"
    ax.set_title(f"c_eff / c, {b}")
    ax.set_xlabel("fit range [mm] (thick: the default)")
    ax.set_ylabel("c_eff / c")
    if len(ranged) < len(rows):
        ax.text(0.02, 0.03, f"{len(rows) - len(ranged)} fit(s) without a value or a stored range",
                transform=ax.transAxes, fontsize=8, color="0.3")  # fmt: skip


def figure_claims(rows: list[dict]) -> Figure:
    """The claims figure (module docstring) from the claim rows of a validation run."""
    figure, axes = plt.subplots(1, 3, figsize=(11.5, 3.4), layout="constrained")
    fits = [row for row in rows if is_default(row) and "x [mm]" not in row]
    _against_b(axes[0], [row for row in fits if row["claim"].startswith("s0")], "s0", "s0 [mfp]")
    _against_b(axes[1], [row for row in fits if row["claim"].startswith("k")], "k", "k")
    _attenuation_panel(axes[2], [row for row in rows if row["claim"].startswith("c_eff")])
    handles = [Line2D([], [], color="k", ls="--", label="the paper's value")] + [
        Line2D([], [], color=colour, marker="o", ls="", label=verdict)
        for verdict, colour in VERDICT_COLOURS.items()
    ]
    figure.legend(handles=handles, loc="outside lower center", ncols=len(handles), frameon=False)
    return figure
