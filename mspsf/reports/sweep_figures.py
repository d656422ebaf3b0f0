"""Maps of a parameter sweep: fitted s0, k and c_eff / c, and the model's FWHM error, over the grid.

Every function takes the Dataset of :func:`mspsf.runs.sweep.run_sweep` (dimensions: the swept
parameters, e.g. ``b`` and ``g``, and ``distance`` in mm) and returns a matplotlib Figure; nothing
here runs a simulation. A map shows two swept parameters as a grid of cells, one cell per point
(equally spaced whatever the values, labelled by the values); the other swept parameters are taken
at their first value, named in the title. Cells of failed points or NaN values are grey and say why
in one word; on the error maps a cell whose |error| is under 10 % has a bold green frame. On the fit
maps a fit whose 95 % interval is missing or wider than +-10 % of the paper's value (:func:`fit_resolved`)
is grey, labelled "unresolved" with its interval, and left out of the colour scale; a resolved fit shows
its value and 95 % half-width.

:func:`figure_transport_maps` draws the transport sweep (:mod:`mspsf.runs.transport_sweep`): each
theory's error against the transport solution over a dense (b, g) grid, the 10 % contour drawn.

A list sweep (``[[points]]``, dimension ``point``) has no grid: :func:`figure_point_results` shows it
point by point instead (s0, k, c_eff / c with their 95 % intervals, and the model's FWHM error per
distance), each point labelled by its swept parameters.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from mspsf.model.paper_values import PAPER_VALUES
from mspsf.validate.radial_moments import fills_cone
from mspsf.validate.reference_file import RESOLUTION
from mspsf.validate.width_regimes import resolved

__all__ = [
    "GOOD_ERROR", "figure_fit_maps", "figure_fwhm_error_maps", "figure_point_results", "figure_theory_maps",
    "figure_transport_maps", "fit_resolved", "map_dims", "write_sweep_figures",
]  # fmt: skip

GOOD_ERROR = 0.10
"""|relative FWHM error| under which a cell is marked as 'model holds'."""


def fit_resolved(ds: xr.Dataset, name: str) -> xr.DataArray:
    """Where the fitted ``name`` (``s0``, ``k`` or ``c_eff_over_c``) is resolved: finite with a finite
    95 % interval (``name_low``, ``name_high``) whose half-width is at most :data:`RESOLUTION` (10 %)
    of the paper's value (:data:`mspsf.model.paper_values.PAPER_VALUES`), the rule by which the
    validation report judges a claim (:func:`mspsf.runs.claims.verdict`): a wider interval cannot tell
    the paper's value from one 10 % away.

    For k and c_eff / c, which are positive by construction, an interval reaching 0 is unresolved too
    (the data do not fix the factor, and s0 runs off along its correlation with k).
    """
    value, low, high = (ds[v].astype(np.float64) for v in (name, f"{name}_low", f"{name}_high"))
    limit = RESOLUTION * PAPER_VALUES[name]
    ok = np.isfinite(value) & np.isfinite(low) & np.isfinite(high) & ((high - low) / 2 <= limit)
    if name != "s0":
        ok &= low > 0
    return ok


def map_dims(ds: xr.Dataset) -> tuple[str, str | None, dict[str, int]]:
    """(x dimension, y dimension or None, the other swept dimensions taken at index 0).

    The x and y dimensions are the first two swept dimensions with more than one value (``b`` before
    ``g`` before ``a`` ...). A list sweep (dimension ``point``) cannot be mapped: ValueError.
    """
    dims = [d for d in ds["error"].dims]
    if dims == ["point"]:
        raise ValueError("a sweep over a list of points has no grid to map; use a [grid] sweep file")
    varying = [d for d in dims if ds.sizes[d] > 1] or dims[:1]
    x = varying[0]
    y = varying[1] if len(varying) > 1 else None
    rest = {d: 0 for d in dims if d not in (x, y)}
    return x, y, rest


def _label(dim: str, value) -> str:
    return f"{value:g}" if isinstance(value, (float, np.floating)) else str(value)


def _fixed_note(ds: xr.Dataset, rest: dict[str, int]) -> str:
    parts = [f"{d} = {_label(d, ds[d].values[i])}" for d, i in rest.items() if ds.sizes[d] > 1]
    return f" ({', '.join(parts)})" if parts else ""


def _cells(ds: xr.Dataset, variable: str, x: str, y: str | None, rest: dict[str, int], **sel) -> np.ndarray:
    """The values of ``variable`` as a (ny, nx) array."""
    da = ds[variable].isel(rest, missing_dims="ignore")
    if sel:
        da = da.sel(sel)
    da = da.transpose(*(d for d in (y, x) if d is not None))
    values = np.asarray(da.values)
    return values.reshape(1, -1) if y is None else values


def _map(
    ax: plt.Axes,
    ds: xr.Dataset,
    values: np.ndarray,
    x: str,
    y: str | None,
    rest: dict[str, int],
    *,
    cmap: str,
    vmin: float,
    vmax: float,
    fmt: str,
    good: np.ndarray | None = None,
    labels: dict[tuple[int, int], str] | None = None,
    unresolved: np.ndarray | None = None,
):
    """One map panel: coloured cells with their values written in, failed cells grey with a word.

    ``labels`` replaces the text of cells (j, i); cells where ``unresolved`` is True are grey (no colour).
    """
    errors = _cells(ds, "error", x, y, rest)
    labels = labels or {}
    if unresolved is not None:
        values = np.where(unresolved, np.nan, values)
    finite = np.isfinite(values)
    shown = np.ma.masked_invalid(np.clip(values, vmin, vmax))
    colormap = plt.get_cmap(cmap).with_extremes(bad="0.85")
    mesh = ax.pcolormesh(
        np.arange(values.shape[1] + 1),
        np.arange(values.shape[0] + 1),
        shown,
        cmap=colormap,
        vmin=vmin,
        vmax=vmax,
    )
    for j in range(values.shape[0]):
        for i in range(values.shape[1]):
            if errors[j, i]:
                text = "failed"
            elif (j, i) in labels:
                text = labels[j, i]
            elif not finite[j, i]:
                text = "no fit"
            else:
                text = fmt.format(np.clip(values[j, i], -999, 999))
                text = ("<" if values[j, i] < -999 else ">") + text if abs(values[j, i]) > 999 else text
            rgba = colormap(mesh.norm(shown[j, i])) if finite[j, i] else (0.85, 0.85, 0.85, 1.0)
            dark = 0.299 * rgba[0] + 0.587 * rgba[1] + 0.114 * rgba[2] < 0.5
            ax.text(i + 0.5, j + 0.5, text, ha="center", va="center", fontsize=7, color="w" if dark else "k")
            if good is not None and good[j, i]:
                ax.add_patch(Rectangle((i + 0.04, j + 0.04), 0.92, 0.92, fill=False, ec="#1a9641", lw=2.5))
    ax.set_xticks(np.arange(values.shape[1]) + 0.5, [_label(x, v) for v in ds[x].values])
    ax.set_xlabel(f"{x} [{ds[x].attrs.get('units', '')}]")
    if y is None:
        ax.set_yticks([])
    else:
        ax.set_yticks(np.arange(values.shape[0]) + 0.5, [_label(y, v) for v in ds[y].values])
        ax.set_ylabel(f"{y} [{ds[y].attrs.get('units', '')}]")
    return mesh


def figure_fit_maps(ds: xr.Dataset) -> Figure:
    """Maps of the fitted shift ``s0`` (mfp), factor ``k`` and ``c_eff_over_c`` (paper: 8, 2/3, ~0.45),
    each resolved cell with its 95 % half-width, unresolved ones (:func:`fit_resolved`) grey and flagged."""
    x, y, rest = map_dims(ds)
    names = [
        ("s0", "shift s0", "mean free paths", "{:.1f}"),
        ("k", "factor k", "1", "{:.2f}"),
        ("c_eff_over_c", "c_eff / c", "1", "{:.2f}"),
    ]
    nx = ds.sizes[x]
    fig, axes = plt.subplots(1, 3, figsize=(3 * max(3.2, 0.75 * nx + 1.5), 3.6), layout="constrained")
    for ax, (name, title, unit, fmt) in zip(axes, names, strict=True):
        values = _cells(ds, name, x, y, rest).astype(np.float64)
        low, high = (_cells(ds, f"{name}_{end}", x, y, rest).astype(np.float64) for end in ("low", "high"))
        resolved = _cells(ds.assign(resolved=fit_resolved(ds, name)), "resolved", x, y, rest).astype(bool)
        labels = {}
        for j, i in zip(*np.nonzero(np.isfinite(values)), strict=True):
            if resolved[j, i]:
                labels[j, i] = f"{fmt.format(values[j, i])}\n±{fmt.format((high[j, i] - low[j, i]) / 2)}"
            else:
                labels[j, i] = f"unresolved\n[{low[j, i]:.3g}, {high[j, i]:.3g}]"
        shown = values[resolved]
        vmin, vmax = (float(shown.min()), float(shown.max())) if shown.size else (0.0, 1.0)
        if vmax <= vmin:
            vmin, vmax = vmin - 0.5, vmax + 0.5
        mesh = _map(
            ax, ds, values, x, y, rest, cmap="viridis", vmin=vmin, vmax=vmax, fmt=fmt, labels=labels,
            unresolved=~resolved,
        )  # fmt: skip
        fig.colorbar(mesh, ax=ax, shrink=0.9, label=f"{title} [{unit}]")
        ax.set_title(f"{title} (paper {PAPER_VALUES[name]:.3g})", fontsize=10)
    fig.suptitle(
        f"Fits of the slice FWHM and the axial attenuation{_fixed_note(ds, rest)}: value ± 95 % half-width\n"
        "grey 'unresolved': interval missing, wider than ±10 % of the paper's or reaching 0 (k, c_eff / c)",
        fontsize=10,
    )
    return fig


def figure_fwhm_error_maps(ds: xr.Dataset, variable: str = "fwhm_rel_error") -> Figure:
    """Maps of the model's relative FWHM error ``variable`` (default the slice's), one per distance.

    (MC - model) / MC in percent, clipped to +-100 %; a green frame where |error| < 10 %. Before the
    model's onset 8/b its FWHM is 0, so the error there is +100 % (cell labelled "<8/b").
    """
    x, y, rest = map_dims(ds)
    distances = ds["distance"].values
    nx = ds.sizes[x]
    width = max(3.0, 0.75 * nx + 1.2)
    fig, axes = plt.subplots(
        1, len(distances), figsize=(width * len(distances) + 1.0, 3.6), layout="constrained", squeeze=False
    )
    mesh = None
    for ax, distance in zip(axes[0], distances, strict=True):
        values = _cells(ds, variable, x, y, rest, distance=distance).astype(np.float64)
        onset = _cells(ds, "before_onset", x, y, rest, distance=distance) > 0
        good = np.isfinite(values) & (np.abs(values) < GOOD_ERROR)
        mesh = _map(
            ax, ds, 100 * values, x, y, rest, cmap="RdBu_r", vmin=-100, vmax=100, fmt="{:+.0f}%", good=good
        )
        for j, i in zip(*np.nonzero(onset & np.isfinite(values)), strict=True):
            ax.text(i + 0.5, j + 0.2, "<8/b", ha="center", va="center", fontsize=6, color="0.85")
        ax.set_title(f"S = {distance:g} mm", fontsize=10)
    fig.colorbar(mesh, ax=axes[0].tolist(), shrink=0.9, label="(MC - theory) / MC [%]")
    what, theory = ERROR_MAPS[variable]
    fig.suptitle(
        f"{theory} error vs the MC {what}; green frame: |error| < {100 * GOOD_ERROR:.0f} %"
        f"{_fixed_note(ds, rest)}",
        fontsize=11,
    )
    return fig


THEORY_ERRORS = {
    "scattered-fluence FWHM": ("fwhm_scattered_mc", "fwhm_scattered_rel_error", "fwhm_saa_rel_error"),
    "second-moment radius (|z| <= S)": ("r2_mc", "r2_model_rel_error", "r2_saa_rel_error"),
}
"""Per quantity: (MC variable with _low/_high intervals, paper-model error, SAA error)."""
_VERDICTS = ("unresolved", "neither", "paper", "SAA", "both")


def theory_verdicts(ds: xr.Dataset, quantity: str) -> xr.DataArray:
    """Per point and distance, which theory is within GOOD_ERROR of the MC (index into the verdicts).

    0 unresolved (:func:`mspsf.validate.width_regimes.resolved`: NaN, under 3 bins or an interval
    wider than +-10 %; for the cone radius also one set by the window,
    :func:`mspsf.validate.radial_moments.fills_cone`),
    1 neither, 2 the paper's model only, 3 the SAA only, 4 both.
    """
    mc_name, paper_name, saa_name = THEORY_ERRORS[quantity]
    mc = ds[mc_name]
    dz = float(ds.attrs.get("dz_mm", 1.0))
    ok = resolved(mc.values, ds[f"{mc_name}_low"].values, ds[f"{mc_name}_high"].values, dz)
    if mc_name == "r2_mc":
        ok &= ~fills_cone(mc.values, mc["distance"].broadcast_like(mc).values)
    ok = xr.DataArray(ok, dims=mc.dims, coords=mc.coords)
    paper = np.abs(ds[paper_name]) < GOOD_ERROR
    saa = np.abs(ds[saa_name]) < GOOD_ERROR
    verdict = xr.where(paper & saa, 4, xr.where(saa, 3, xr.where(paper, 2, 1)))
    return xr.where(ok, verdict, 0)


def figure_theory_maps(ds: xr.Dataset) -> Figure:
    """Where each theory is within 10 % of the MC: one row per quantity, one column per distance."""
    x, y, rest = map_dims(ds)
    distances = ds["distance"].values
    nx = ds.sizes[x]
    width = max(3.0, 0.75 * nx + 1.2)
    fig, axes = plt.subplots(
        len(THEORY_ERRORS), len(distances), figsize=(width * len(distances) + 1.0, 3.4 * len(THEORY_ERRORS)),
        layout="constrained", squeeze=False,
    )  # fmt: skip
    colours = matplotlib.colors.ListedColormap(["0.85", "#d7191c", "#fdae61", "#abd9e9", "#1a9641"])
    for row, quantity in zip(axes, THEORY_ERRORS, strict=True):
        verdicts = theory_verdicts(ds, quantity)
        for ax, distance in zip(row, distances, strict=True):
            values = _cells(ds.assign(verdict=verdicts), "verdict", x, y, rest, distance=distance)
            values = values.astype(np.float64)
            ax.pcolormesh(
                np.arange(values.shape[1] + 1), np.arange(values.shape[0] + 1), values, cmap=colours,
                vmin=-0.5, vmax=4.5,
            )  # fmt: skip
            errors = _cells(ds, "error", x, y, rest)
            for j in range(values.shape[0]):
                for i in range(values.shape[1]):
                    text = "failed" if errors[j, i] else _VERDICTS[int(values[j, i])]
                    ax.text(i + 0.5, j + 0.5, text, ha="center", va="center", fontsize=7)
            ax.set_xticks(np.arange(values.shape[1]) + 0.5, [_label(x, v) for v in ds[x].values])
            ax.set_xlabel(f"{x} [{ds[x].attrs.get('units', '')}]")
            if y is not None:
                ax.set_yticks(np.arange(values.shape[0]) + 0.5, [_label(y, v) for v in ds[y].values])
                ax.set_ylabel(f"{y} [{ds[y].attrs.get('units', '')}]")
            ax.set_title(f"{quantity}, S = {distance:g} mm", fontsize=9)
    fig.suptitle(
        f"Which theory is within {100 * GOOD_ERROR:.0f} % of the Monte Carlo{_fixed_note(ds, rest)}\n"
        "(paper's model, SAA, both, neither; grey: MC width not resolved)",
        fontsize=11,
    )
    return fig


def figure_transport_maps(ds: xr.Dataset) -> Figure:
    """Each theory's FWHM error against the transport solution, (transport - theory) / transport, over
    (b, g): one row per theory (the variables with a ``theory`` attribute), one column per distance;
    colour clipped at +-50 %, black contour at +-10 %; the blend's training media (not held out) are
    hatched."""
    names = [n for n in ds.data_vars if "theory" in ds[n].attrs]
    distances = ds["distance"].values
    fig, axes = plt.subplots(
        len(names), len(distances), figsize=(4.0 * len(distances) + 1.0, 2.8 * len(names)),
        layout="constrained", squeeze=False, sharex=True, sharey=True,
    )  # fmt: skip
    b, g = ds["b"].values, ds["g"].values
    mesh = None
    for row, name in zip(axes, names, strict=True):
        for ax, distance in zip(row, distances, strict=True):
            e = ds[name].sel(distance=distance).transpose("g", "b").values
            mesh = ax.pcolormesh(b, g, 100 * e, cmap="RdBu", vmin=-50, vmax=50, shading="nearest")
            finite = np.where(np.isfinite(e), np.abs(e), 10.0)
            if np.any(finite < GOOD_ERROR) and np.any(finite >= GOOD_ERROR):
                ax.contour(b, g, finite, levels=[GOOD_ERROR], colors="k", linewidths=1.2)
            if ds[name].attrs.get("judged") == "held out":
                half = 0.5 * float(np.min(np.diff(g))) if g.size > 1 else 0.01
                for j in np.flatnonzero(~ds["held_out"].values.astype(bool)):
                    ax.axhspan(g[j] - half, g[j] + half, facecolor="none", edgecolor="0.3", hatch="///", lw=0)
            ax.set_xscale("log")
            ax.set_title(f"{ds[name].attrs['theory']}, S = {distance:g} mm", fontsize=9)
            ax.set_xlabel("b [1/mm]")
            ax.set_ylabel("g")
    if mesh is not None:
        fig.colorbar(mesh, ax=axes.ravel().tolist(), shrink=0.6, label="(transport - theory) / transport [%]")
    fig.suptitle(
        f"Where each theory holds against the transport solution (black: |error| = {100 * GOOD_ERROR:.0f} %; "
        f"{ds.sizes['b'] * ds.sizes['g']} media)",
        fontsize=11,
    )
    return fig


ERROR_MAPS = {
    "fwhm_rel_error": ("slice FWHM", "Model"),
    "fwhm_scattered_rel_error": ("scattered-fluence FWHM", "Model"),
    "fwhm_saa_rel_error": ("scattered-fluence FWHM", "SAA"),
    "fwhm_scattered_transport_rel_error": ("scattered-fluence FWHM", "Transport"),
}
"""Error variables that figure_fwhm_error_maps draws: (what the MC measured, which theory)."""


def _point_labels(ds: xr.Dataset) -> list[str]:
    swept = [d for d in ds["point"].coords if d != "point" and ds[d].dims == ("point",)]
    return ["\n".join(f"{d}={_label(d, ds[d].values[i])}" for d in swept) for i in range(ds.sizes["point"])]


def figure_point_results(ds: xr.Dataset) -> Figure:
    """A list sweep point by point: s0, k and c_eff / c with their intervals, and the FWHM error.

    Resolved fits (:func:`fit_resolved`) are filled dots with their 95 % intervals; unresolved ones are
    not drawn as values: their tick label says "unresolved" for that panel, with the interval.
    """
    if ds["error"].dims != ("point",):
        raise ValueError("figure_point_results draws a list sweep (dimension 'point'); a grid gets maps")
    n = ds.sizes["point"]
    x = np.arange(n)
    fig, axes = plt.subplots(1, 4, figsize=(4 * max(3.0, 0.5 * n + 1.5), 3.8), layout="constrained")
    labels = _point_labels(ds)
    for i, message in enumerate(ds["error"].values):
        if message:
            labels[i] += "\nfailed"
    for ax in axes:
        ax.set_xticks(x, labels, fontsize=7)
    for ax, (name, title) in zip(axes, (("s0", "shift s0 [mfp]"), ("k", "factor k"),
                                        ("c_eff_over_c", "c_eff / c")), strict=False):  # fmt: skip
        resolved = fit_resolved(ds, name).values
        value = np.where(resolved, ds[name].values.astype(np.float64), np.nan)
        low, high = (ds[f"{name}_{end}"].values.astype(np.float64) for end in ("low", "high"))
        ax.plot(x, value, "o", color="C0")
        ax.vlines(x, np.where(resolved, low, np.nan), np.where(resolved, high, np.nan), color="C0",
                  label="95 % interval")  # fmt: skip
        ax.axhline(PAPER_VALUES[name], color="grey", ls="--", lw=1, label=f"paper {PAPER_VALUES[name]:.3g}")
        ax.set_xticks(x, [
            label if resolved[i] or not np.isfinite(ds[name].values[i])
            else f"{label}\nunresolved\n[{low[i]:.3g}, {high[i]:.3g}]" for i, label in enumerate(labels)
        ], fontsize=7)  # fmt: skip
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8)
    ax = axes[3]
    for distance in ds["distance"].values:
        ax.plot(x, ds["fwhm_rel_error"].sel(distance=distance).values, "o", label=f"{distance:g} mm")
    ax.axhspan(-GOOD_ERROR, GOOD_ERROR, color="green", alpha=0.15, label=f"|error| < {GOOD_ERROR:.0%}")
    ax.set_yscale("symlog", linthresh=GOOD_ERROR)  # errors run from a few % to -50 and beyond
    ax.set_title("model FWHM error (MC - model) / MC", fontsize=10)
    ax.legend(fontsize=8)
    fig.suptitle("Sweep over a list of points", fontsize=11)
    return fig


def write_sweep_figures(ds: xr.Dataset, folder: str | Path) -> list[Path]:
    """Write ``sweep_fits.png``, ``sweep_fwhm_error.png``, ``sweep_fwhm_scattered_error.png`` and,
    with the SAA columns, ``sweep_fwhm_saa_error.png`` and ``sweep_theories.png``, with the transport
    column (``analysis.transport``), ``sweep_fwhm_transport_error.png`` (grid sweeps) or
    ``sweep_points.png`` (list sweeps) into ``folder``; return their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    if ds["error"].dims == ("point",):
        figures = [("sweep_points", figure_point_results)]
    else:
        figures = [
            ("sweep_fits", figure_fit_maps),
            ("sweep_fwhm_error", figure_fwhm_error_maps),
            ("sweep_fwhm_scattered_error", lambda d: figure_fwhm_error_maps(d, "fwhm_scattered_rel_error")),
        ]
        if "fwhm_saa_rel_error" in ds:
            figures += [
                ("sweep_fwhm_saa_error", lambda d: figure_fwhm_error_maps(d, "fwhm_saa_rel_error")),
                ("sweep_theories", figure_theory_maps),
            ]
        transport = ds.get("fwhm_scattered_transport_rel_error")
        if transport is not None and bool(np.isfinite(transport).any()):
            figures.append(
                (
                    "sweep_fwhm_transport_error",
                    lambda d: figure_fwhm_error_maps(d, "fwhm_scattered_transport_rel_error"),
                )
            )
    out = []
    for name, draw in figures:
        fig = draw(ds)
        path = folder / f"{name}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        out.append(path)
    return out
