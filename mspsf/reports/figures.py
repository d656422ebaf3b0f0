"""The paper's Figures 1, 3, 4 and 5, a convergence figure and the two references, from a stored analysis.

Every function takes the analysis :class:`xarray.Dataset` written by :mod:`mspsf.runs.validation`
(coordinates ``b`` in 1/mm, ``x`` and ``z`` in mm) and returns a matplotlib Figure; nothing here runs
a simulation. Variables used are named in each docstring. :data:`ALL_FIGURES` lists them in the paper's
order, :data:`CAPTIONS` gives each its title and caption (what it shows, from which tally).

Images show only what the seed batches resolve: a pixel whose standard error over the batches exceeds
:data:`MAX_PIXEL_ERROR` of its value is grey, and the colour scale runs over the resolved pixels.
Legends sit outside the axes.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

MAX_PIXEL_ERROR = 0.3
"""Largest relative standard error over the seed batches of a pixel drawn in an image (about 11 events:
a single event has a relative error of 1 whatever the number of batches)."""
UNRESOLVED_GREY = "0.8"
SIDE_VIEW_BLOCKS = (1, 2, 4, 8)
"""Pixels per block edge the Fig. 1 side views may be shown in (the tally's pixels are 2 mm)."""


def _b_label(b: float) -> str:
    return f"b = {b:g} /mm"


def _colours() -> list[str]:
    return plt.rcParams["axes.prop_cycle"].by_key()["color"]


def resolved_image(values: np.ndarray, stderr: np.ndarray) -> np.ma.MaskedArray:
    """``values`` masked where not resolved: not positive, or with a standard error over the seed batches
    above :data:`MAX_PIXEL_ERROR` of the value."""
    values, stderr = np.asarray(values, dtype=np.float64), np.asarray(stderr, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = (values > 0) & (stderr <= MAX_PIXEL_ERROR * values)
    return np.ma.masked_where(~ok, values)


def _log_norm(images: list[np.ma.MaskedArray]) -> LogNorm | None:
    """One log colour scale over the resolved pixels of ``images``; None when none is resolved."""
    shown = np.concatenate([image.compressed() for image in images])
    if not shown.size:
        return None
    return LogNorm(vmin=float(shown.min()), vmax=float(shown.max()))


def _block_means(values: np.ndarray, factor: int) -> np.ndarray:
    """Means over ``factor`` x ``factor`` blocks of the last two axes (the last block of a row or column
    may be smaller)."""
    for axis in (-2, -1):
        starts = np.arange(0, values.shape[axis], factor)
        counts = np.diff(np.append(starts, values.shape[axis]))
        shape = [1] * values.ndim
        shape[axis] = counts.size
        values = np.add.reduceat(values, starts, axis=axis) / counts.reshape(shape)
    return values


def _block_edges(centres: np.ndarray, factor: int) -> np.ndarray:
    """Edges (mm) of the blocks of ``factor`` pixels with the given (evenly spaced) centres."""
    step = centres[1] - centres[0]
    edges = np.append(centres - step / 2, centres[-1] + step / 2)
    return np.append(edges[:-1:factor], edges[-1])


def side_view_images(analysis: xr.Dataset) -> tuple[int, list[np.ma.MaskedArray]]:
    """The Fig. 1 side views in the smallest block of :data:`SIDE_VIEW_BLOCKS` pixels in which half the
    pixels of the median view are resolved (else the largest): (block, one masked image per b).

    Each block's mean and standard error come from the seed batches (``fig1_side_view_batches``
    (fig1_b, view_batch, view_z, view_x)), so the error of a block is exact whatever the correlation
    of its pixels.
    """
    batches = (
        analysis["fig1_side_view_batches"].transpose("fig1_b", "view_batch", ...).values.astype(np.float64)
    )
    for block in SIDE_VIEW_BLOCKS:
        means = _block_means(batches, block)
        errors = means.std(axis=1, ddof=1) / np.sqrt(means.shape[1])
        images = [resolved_image(m, e) for m, e in zip(means.mean(axis=1), errors, strict=True)]
        if np.median([image.count() / image.size for image in images]) >= 0.5:
            break
    return block, images


def figure_side_views(analysis: xr.Dataset) -> Figure:
    """Fig. 1 analog: side views at rising b on one log colour scale, in blocks of pixels the batches
    resolve (:func:`side_view_images`), unresolved blocks grey; and the volpath spot check: the strip's
    column totals from volpath and the custom tracer with 95 % error bars, and their ratio beside the
    ratio of the strips' totals the check judges (``volpath_strip_renders`` (volpath_render, strip_z,
    strip_x), ``tracer_strip_batches`` (tracer_batch, ...), ``volpath_total_ratio`` with ``_low`` /
    ``_high``)."""
    bs = analysis["fig1_b"].values
    block, images = side_view_images(analysis)
    norm = _log_norm(images)
    shown = [i for i, image in enumerate(images) if image.count()]
    fig = plt.figure(figsize=(3.2 * max(len(shown), 2) + 1.2, 7.6), layout="constrained")
    top, bottom = fig.subfigures(2, 1, height_ratios=[1.15, 1])
    x, z = (_block_edges(analysis[c].values, block) for c in ("view_x", "view_z"))
    pixel = float(analysis["view_x"].values[1] - analysis["view_x"].values[0]) * block
    mesh = None
    axes = top.subplots(1, max(len(shown), 1), squeeze=False)[0]
    cmap = plt.get_cmap("inferno").with_extremes(bad=UNRESOLVED_GREY)
    for ax, i in zip(axes, shown, strict=False):
        mesh = ax.pcolormesh(x, z, images[i], norm=norm, cmap=cmap)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_title(
            f"{_b_label(bs[i])}\n{images[i].count() / images[i].size:.0%} of pixels resolved", fontsize=9
        )
    axes[0].set_ylabel("z [mm]")
    if mesh is not None:
        units = analysis["fig1_side_view"].attrs.get("units", "1/(mm^2 sr)")
        top.colorbar(mesh, ax=axes.tolist(), label=f"radiance per unit launched power [{units}]", shrink=0.8)
    left_out = [f"{b:g}" for i, b in enumerate(bs) if i not in shown]
    top.suptitle(
        f"Side views at rising b, {pixel:g} mm pixels, one colour scale; grey: not resolved"
        + (f"; b = {', '.join(left_out)} /mm: no pixel resolved" if left_out else ""),
        fontsize=10,
    )
    _spot_check_panels(analysis, bottom)
    return fig


def _column_totals(replicates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error over the replicates (axis 0) of the strip's column totals (sum over z)."""
    totals = replicates.sum(axis=1)
    return totals.mean(axis=0), totals.std(axis=0, ddof=1) / np.sqrt(totals.shape[0])


def _spot_check_panels(analysis: xr.Dataset, subfigure) -> None:
    """The volpath spot check: both estimators' column totals (95 % error bars) and their ratio, beside
    the ratio of the whole strip's totals (the judged quantity) with its 95 % interval."""
    strip_x = analysis["strip_x"].values
    volpath, volpath_se = _column_totals(analysis["volpath_strip_renders"].values)
    tracer, tracer_se = _column_totals(analysis["tracer_strip_batches"].values)
    values, ratio_axis = subfigure.subplots(1, 2)
    for (mean, se), style, label in (
        ((tracer, tracer_se), "o-", f"custom light tracer ({analysis.sizes['tracer_batch']} batches)"),
        ((volpath, volpath_se), "s--", f"Mitsuba volpath ({analysis.sizes['volpath_render']} renders)"),
    ):
        values.errorbar(strip_x, mean, yerr=1.96 * se, fmt=style, capsize=3, label=label)
    values.set_xlabel("x [mm]")
    values.set_ylabel("column total of the strip [1/(mm^2 sr)]")
    values.set_title("both estimators per column", fontsize=9)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = volpath / tracer
        ratio_se = np.abs(ratio) * np.hypot(volpath_se / volpath, tracer_se / tracer)
    ratio_axis.errorbar(strip_x, ratio, yerr=1.96 * ratio_se, fmt="o", color="C2", capsize=3,
                        label="volpath / tracer per column")  # fmt: skip
    total = [float(analysis[f"volpath_total_ratio{end}"]) for end in ("", "_low", "_high")]
    label = f"whole strip (judged): {total[0]:.3f} [{total[1]:.3f}, {total[2]:.3f}]"
    ratio_axis.axhspan(total[1], total[2], color="C2", alpha=0.25, lw=0, label=label)
    ratio_axis.axhline(1.0, color="k", lw=1, ls=":", label="ratio 1")
    ratio_axis.set_xlabel("x [mm]")
    ratio_axis.set_ylabel("volpath / tracer")
    ratio_axis.set_title("their ratio", fontsize=9)
    handles = [h for ax in (values, ratio_axis) for h in ax.get_legend_handles_labels()[0]]
    subfigure.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8)
    subfigure.suptitle(
        "volpath spot check: first 40 mm of a 5 mm beam, b = 0.05 /mm, 4 mm pixels (error bars, band: 95 %)",
        fontsize=10,
    )


def figure_slice(analysis: xr.Dataset) -> Figure:
    """Fig. 3: the MC slice in the laser plane on one log scale, one panel per b, resolved pixels only
    (``slice_image`` and ``slice_image_stderr`` (b, z_image, x_image), |z| <= 100 mm); the colour scale
    runs over the resolved pixels of every panel."""
    image, error = analysis["slice_image"], analysis["slice_image_stderr"]
    bs = image["b"].values
    fig, axes = plt.subplots(
        len(bs), 1, figsize=(9, 2.2 * len(bs) + 0.8), layout="constrained", squeeze=False
    )
    shown = [resolved_image(image.sel(b=b).values, error.sel(b=b).values) for b in bs]
    norm = _log_norm(shown)
    cmap = plt.get_cmap("viridis").with_extremes(bad=UNRESOLVED_GREY)
    mesh = None
    for ax, b, values in zip(axes[:, 0], bs, shown, strict=True):
        if values.count():
            mesh = ax.pcolormesh(image["x_image"], image["z_image"], values, norm=norm, cmap=cmap)
        ax.set_facecolor(UNRESOLVED_GREY)
        ax.set_ylabel("z [mm]")
        ax.set_title(
            f"{_b_label(b)} ({values.count() / values.size:.0%} of pixels resolved)", fontsize=10, loc="left"
        )
    if mesh is not None:
        units = image.attrs.get("units", "1/mm^3 per photon")
        fig.colorbar(mesh, ax=axes[:, 0].tolist(), label=f"event density [{units}]", shrink=0.6, pad=0.01)
    axes[-1, 0].set_xlabel("x, distance from the entry point [mm]")
    fig.suptitle(
        f"Laser-plane slice of scattering events within {analysis.attrs.get('max_angle_deg', 'none')} deg "
        "of the beam (log scale; grey: not resolved)",
        fontsize=11,
    )
    return fig


FWHM_STYLES = (
    ("-", "MC (band: 95 % interval)"),
    ("--", "model, 2/3 factor, shifted 8/b"),
    (":", "model, 2/3 factor, unshifted"),
)


def _fwhm_panel(ax: plt.Axes, analysis: xr.Dataset, variable: str, title: str) -> None:
    """FWHM vs distance of ``variable`` (with ``_low``/``_high``) for each b, beside the model."""
    x = analysis["x"].values
    for colour, b in zip(_colours(), analysis["b"].values, strict=False):
        low, high = analysis[f"{variable}_low"].sel(b=b).values, analysis[f"{variable}_high"].sel(b=b).values
        ax.fill_between(x, np.maximum(low, 0.0), high, color=colour, alpha=0.25, lw=0)
        ax.plot(x, analysis[variable].sel(b=b).values, FWHM_STYLES[0][0], color=colour)
        for (style, _), model in zip(
            FWHM_STYLES[1:], ("model_fwhm_shifted", "model_fwhm_unshifted"), strict=True
        ):
            ax.plot(x, analysis[model].sel(b=b).values, style, color=colour, lw=1)
    ax.set_xlabel("x, distance from the entry point [mm]")
    ax.set_ylabel("FWHM [mm]")
    ax.set_title(title, fontsize=10)
    finite = np.isfinite(analysis[variable].values)
    ax.set_ylim(0, 1.3 * (np.nanmax(analysis[variable].values) if finite.any() else 1.0))


def figure_profiles_and_fwhm(analysis: xr.Dataset) -> Figure:
    """Fig. 4: normalised profiles vs the model Gaussian, and FWHM vs distance for each b; one legend
    below the panels.

    Uses ``profile`` (b, z) of the scattered fluence, ``profile_distance`` (b), ``profile_model_sigma``
    (b); the FWHM curves with their ``_low`` / ``_high`` bounds: ``fwhm_radial_slice`` and
    ``fwhm_radial_fluence`` (the radial estimators' core FWHM, jackknife bands), ``fwhm`` /
    ``fwhm_scattered`` (the slab estimators, jackknife bands); ``model_fwhm_shifted`` and
    ``model_fwhm_unshifted`` (b, x).
    """
    fig = plt.figure(figsize=(17, 9.5), layout="constrained")
    grid = fig.add_gridspec(2, 3)
    left = fig.add_subplot(grid[:, 0])
    z = analysis["z"].values
    for colour, b in zip(_colours(), analysis["b"].values, strict=False):
        profile = analysis["profile"].sel(b=b).values
        peak = np.nanmax(profile) if np.any(np.isfinite(profile)) else np.nan
        sigma = float(analysis["profile_model_sigma"].sel(b=b))
        if np.isfinite(peak) and peak > 0:
            left.plot(z, profile / peak, color=colour)
        if np.isfinite(sigma) and sigma > 0:
            left.plot(z, np.exp(-0.5 * (z / sigma) ** 2), "--", color=colour, lw=1)
    distances = sorted({float(d) for d in analysis["profile_distance"].values})
    left.set_xlabel("z [mm]")
    left.set_ylabel("profile / its peak")
    left.set_xlim(-150, 150)
    left.set_title(
        f"scattered-fluence profile at x = {', '.join(f'{d:g}' for d in distances)} mm\n"
        "(dashed: Gaussian of the model's width)",
        fontsize=10,
    )
    panels = (
        ((0, 1), "fwhm_radial_slice", "core FWHM, radial slice (the default; band: jackknife)"),
        ((0, 2), "fwhm_radial_fluence", "core FWHM, radial fluence (no direction filter)"),
        ((1, 1), "fwhm", "naive FWHM, slab slice (the paper's literal estimator)"),
        ((1, 2), "fwhm_scattered", "naive FWHM, slab scattered fluence"),
    )
    for (row, column), variable, title in panels:
        _fwhm_panel(fig.add_subplot(grid[row, column]), analysis, variable, title)
    handles = [
        Patch(color=c, label=_b_label(b)) for c, b in zip(_colours(), analysis["b"].values, strict=False)
    ]
    handles += [Line2D([], [], color="k", ls=style, lw=1, label=label) for style, label in FWHM_STYLES]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8)
    return fig


def figure_attenuation(analysis: xr.Dataset) -> Figure:
    """Fig. 5: axial energy density with exp(-c s) and the fitted exp(-c_eff s): linear against the
    optical depth c s (every b spans the panel), log against the distance s in mm; one legend below.

    Uses ``axis`` (b, axis_x) normalised to 1 at the first bin, ``extinction``, ``c_eff`` (b).
    """
    fig, (linear, log) = plt.subplots(1, 2, figsize=(12, 5.0), layout="constrained")
    x = analysis["axis_x"].values
    handles = []
    for colour, b in zip(_colours(), analysis["b"].values, strict=False):
        energy = analysis["axis"].sel(b=b).values
        c = float(analysis["extinction"].sel(b=b))
        c_eff = float(analysis["c_eff"].sel(b=b))
        linear.plot(c * x, energy, color=colour)
        log.plot(x, energy, color=colour)
        log.plot(x, np.exp(-c * x), ":", color=colour, lw=1)
        label = _b_label(b)
        if np.isfinite(c_eff):
            linear.plot(c * x, np.exp(-c_eff * x), "--", color=colour, lw=1)
            log.plot(x, np.exp(-c_eff * x), "--", color=colour, lw=1)
            label += f", c_eff = {c_eff / c:.2f} c"
        else:
            label += ", c_eff not fitted"
        handles.append(Patch(color=colour, label=label))
    depth = np.linspace(0.0, 6.0, 121)
    linear.plot(depth, np.exp(-depth), "k:", lw=1)
    linear.set_xlim(0, 6)
    linear.set_ylim(0, 1.05)
    linear.set_xlabel("optical depth c s [mean free paths]")
    linear.set_title("linear, against the optical depth", fontsize=10)
    log.set_yscale("log")
    positive = analysis["axis"].values[analysis["axis"].values > 0]
    if positive.size:
        log.set_ylim(max(positive.min(), 1e-8), 2.0)
    log.set_xlabel("s, distance along the beam axis [mm]")
    log.set_title("log, against the distance", fontsize=10)
    for ax in (linear, log):
        ax.set_ylabel("axial energy density / its first bin")
    handles += [
        Line2D([], [], color="k", lw=1.5, label="MC"),
        Line2D([], [], color="k", ls=":", lw=1, label="exp(-c s)"),
        Line2D([], [], color="k", ls="--", lw=1, label="exp(-c_eff s), fitted"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8)
    return fig


def figure_convergence(analysis: xr.Dataset) -> Figure:
    """Relative standard error of each radial width vs photons, one panel per checked distance
    (``convergence_rel_error`` (b, statistic, distance, photons)), with the 1/sqrt(N) slope; one legend
    to the right."""
    distances = analysis["distance"].values
    fig, axes = plt.subplots(
        1, len(distances), figsize=(4.2 * len(distances) + 2.5, 4.4), layout="constrained", squeeze=False
    )
    photons = analysis["photons"].values
    styles = ["o-", "s--", "^-.", "v:"]
    statistics = analysis["statistic"].values
    for ax, d in zip(axes[0], distances, strict=True):
        for colour, b in zip(_colours(), analysis["b"].values, strict=False):
            for style, stat in zip(styles, statistics, strict=False):
                error = 100 * analysis["convergence_rel_error"].sel(b=b, statistic=stat, distance=d).values
                ax.loglog(photons, error, style, color=colour, ms=4)
        ax.loglog(photons, 10.0 * np.sqrt(photons[0] / photons), "k:", lw=1)
        ax.set_xlabel("photons")
        ax.set_title(f"x = {d:g} mm", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel("relative standard error [%]")
    handles = [
        Patch(color=c, label=_b_label(b)) for c, b in zip(_colours(), analysis["b"].values, strict=False)
    ]
    handles += [
        Line2D([], [], color="k", ls=s[1:], marker=s[0], label=str(stat))
        for s, stat in zip(styles, statistics, strict=False)
    ]
    handles.append(Line2D([], [], color="k", ls=":", lw=1, label="1/sqrt(N)"))
    fig.legend(handles=handles, loc="outside right upper", fontsize=8)
    fig.suptitle("Radial widths: relative standard error vs photons (first collisions left out)", fontsize=11)
    return fig


def figure_references(analysis: xr.Dataset) -> Figure:
    """FWHM of the scattered fluence from both Monte Carlo references (``reference_fwhm`` with
    ``_low`` / ``_high``, dims engine, b, x), one panel per b; bands clipped at 0 mm (a width)."""
    bs = analysis["b"].values
    fig, axes = plt.subplots(1, len(bs), figsize=(3.6 * len(bs), 4.2), layout="constrained", squeeze=False)
    x = analysis["x"].values
    engines = analysis["engine"].values
    for ax, b in zip(axes[0], bs, strict=True):
        for colour, engine, style in zip(_colours(), engines, ("-", "--"), strict=False):
            curve = analysis.sel(b=b, engine=engine)
            low = np.maximum(curve["reference_fwhm_low"].values, 0.0)
            ax.fill_between(x, low, curve["reference_fwhm_high"].values, color=colour, alpha=0.25, lw=0)
            ax.plot(x, curve["reference_fwhm"].values, style, color=colour)
        ax.set_ylim(bottom=0)
        ax.set_title(_b_label(b), fontsize=10)
        ax.set_xlabel("x [mm]")
    axes[0, 0].set_ylabel("FWHM of the scattered fluence [mm]")
    handles = [
        Line2D([], [], color=c, ls=s, label=f"{e} engine (band: 95 %)")
        for c, e, s in zip(_colours(), engines, ("-", "--"), strict=False)
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8)
    fig.suptitle("The two Monte Carlo references", fontsize=11)
    return fig


ALL_FIGURES = {
    "fig1_side_views": figure_side_views,
    "fig3_slice": figure_slice,
    "fig4_profiles_fwhm": figure_profiles_and_fwhm,
    "fig5_attenuation": figure_attenuation,
    "convergence": figure_convergence,
    "references": figure_references,
}
"""The report's figures by file name, in the paper's order (1, 3, 4, 5), then the two of this project."""

CAPTIONS = {
    "fig1_side_views": (
        "Fig. 1: the laser in the tank at rising b, and the volpath spot check",
        "Top: side views of a 1 mm beam in a 184 x 200 x 200 mm tank, as seen by an orthographic camera "
        "at +y (the custom engine's side_view tally: radiance per unit launched power, next-event "
        "estimation), all on one log colour scale so that the views compare. The tally's 2 mm pixels "
        "are averaged in blocks, the smallest (up to 8 x 8) in which half the pixels of the median view "
        "are resolved; blocks whose standard error over the seed batches exceeds 30 % of their value "
        "are grey. Bottom: the spot check of that tally "
        "against Mitsuba's stock volpath on the first 40 mm of a 5 mm beam at b = 0.05 /mm (4 mm pixels, "
        "|z| <= 6 mm): per column the strip's total from both estimators and their ratio, with 95 % error "
        "bars from the spread of the renders and batches; the band is the ratio of the whole strip's "
        "totals with its 95 % interval, the quantity the check judges (Welch's test).",
    ),
    "fig3_slice": (
        "Fig. 3: Monte Carlo slice in the laser plane",
        "Scattering events in the slab |y| < dy/2 of photons travelling within max_angle of the beam "
        "(the slice tally, the paper's density estimate of section 3.3), averaged over the seed batches, "
        "|z| <= 100 mm, one panel per b, all on one log colour scale. Pixels whose standard error over "
        "the batches exceeds 30 % of their value (fewer than about 11 events) are grey: they are the "
        "speckle of single events, and the colour scale starts at the faintest resolved pixel, so the "
        "colours show structure the data resolve.",
    ),
    "fig4_profiles_fwhm": (
        "Fig. 4: profiles and FWHM against distance",
        "Left: the normalised lateral profile of the scattered fluence (fluence tally, first collisions "
        "out) at the profile distance, with the Gaussian of the model's width (eq. 1 with the 2/3 factor "
        "at S - 8/b). Right: FWHM against the distance from the entry point for each b, from four "
        "tallies: the radial slice and radial fluence (core FWHM of a smooth fit, jackknife intervals "
        "over the seed batches; the radial slice is the default estimator) and the laser-plane slab's "
        "slice and scattered fluence (naive half maximum, jackknife intervals), each beside the model "
        "shifted by 8/b (the paper's) and unshifted.",
    ),
    "fig5_attenuation": (
        "Fig. 5: attenuation along the beam axis",
        "The axial energy density (axis tally: fluence within the axis radius, uncollided and "
        "scattered), normalised to its first bin, with Beer-Lambert exp(-c s) and the fitted exp(-c_eff "
        "s) (unweighted log-linear fit from 3 to 23 mean free paths). Left, linear against the optical "
        "depth c s, where exp(-c s) is one curve for every b and each fit's slope is c_eff / c; right, "
        "log against the distance in mm. The paper reports c_eff about 0.45 c for the densest medium.",
    ),
    "convergence": (
        "Convergence of the radial widths with photons",
        "Relative standard error of each width of the radial_slice tally (first collisions left out; "
        "names as in the tables: fwhm_core, rms_radius, r50, r90) against the photons per estimate, from the "
        "spread over groups of seed batches, with a 1/sqrt(N) line for the slope. The largest size has "
        "only 2 groups, so its point is uncertain by about 70 %; tests/runs/test_radial_convergence.py "
        "measures the slope with 32-256 groups.",
    ),
    "references": (
        "The two Monte Carlo references side by side",
        "FWHM of the scattered fluence (fluence tally) against distance from the custom engine and the "
        "Mitsuba 3 light tracer, each from its own seed batches (bands: 95 % jackknife intervals, "
        "clipped at 0 mm where an interval of a narrow width reaches below it).",
    ),
}
"""Per figure in :data:`ALL_FIGURES`: (title, caption) for the report."""
