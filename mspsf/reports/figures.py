"""The paper's Figures 3-5 and a convergence figure, drawn from a stored analysis dataset.

Every function takes the analysis :class:`xarray.Dataset` written by :mod:`mspsf.runs.validation`
(coordinates ``b`` in 1/mm, ``x`` and ``z`` in mm) and returns a matplotlib Figure; nothing here runs
a simulation. Variables used are named in each docstring.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure


def _b_label(b: float) -> str:
    return f"b = {b:g} /mm"


def figure_slice(analysis: xr.Dataset) -> Figure:
    """Fig. 3: the MC slice in the laser plane on a log scale, one panel per b, cropped to where the beam
    is (``slice_image`` (b, z_image, x_image), stored for |z| <= 100 mm)."""
    image = analysis["slice_image"]
    bs = image["b"].values
    fig, axes = plt.subplots(
        len(bs), 1, figsize=(9, 2.2 * len(bs) + 0.8), layout="constrained", squeeze=False
    )
    for ax, b in zip(axes[:, 0], bs, strict=True):
        values = image.sel(b=b).values
        positive = values[values > 0]
        if positive.size:
            norm = LogNorm(vmin=max(positive.max() * 1e-5, positive.min()), vmax=positive.max())
            mesh = ax.pcolormesh(
                image["x_image"], image["z_image"], np.where(values > 0, values, np.nan), norm=norm
            )
            fig.colorbar(mesh, ax=ax, label="events / mm^3 / photon", pad=0.01)
        ax.set_ylabel("z [mm]")
        ax.set_title(_b_label(b), fontsize=10, loc="left")
    axes[-1, 0].set_xlabel("x, distance from the entry point [mm]")
    fig.suptitle(
        "Monte Carlo slice in the laser plane |y| < dy/2: scattering events of photons within "
        f"{analysis.attrs.get('max_angle_deg', 'none')} deg of the beam (log scale)",
        fontsize=11,
    )
    return fig


def _fwhm_panel(ax: plt.Axes, analysis: xr.Dataset, variable: str, title: str) -> None:
    """FWHM vs distance of ``variable`` (with ``_low``/``_high``) for each b, beside the model."""
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    x = analysis["x"].values
    for i, b in enumerate(analysis["b"].values):
        colour = colours[i % len(colours)]
        low, high = analysis[f"{variable}_low"].sel(b=b).values, analysis[f"{variable}_high"].sel(b=b).values
        ax.fill_between(x, low, high, color=colour, alpha=0.25, lw=0)
        ax.plot(x, analysis[variable].sel(b=b).values, color=colour, label=f"MC, {_b_label(b)}")
        ax.plot(x, analysis["model_fwhm_shifted"].sel(b=b).values, "--", color=colour, lw=1)
        ax.plot(x, analysis["model_fwhm_unshifted"].sel(b=b).values, ":", color=colour, lw=1)
    ax.plot([], [], "k--", lw=1, label="model, 2/3 factor, shifted 8/b")
    ax.plot([], [], "k:", lw=1, label="model, 2/3 factor, unshifted")
    ax.set_xlabel("x, distance from the entry point [mm]")
    ax.set_ylabel("FWHM [mm]")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7)
    finite = np.isfinite(analysis[variable].values)
    ax.set_ylim(0, 1.3 * (np.nanmax(analysis[variable].values) if finite.any() else 1.0))


def figure_profiles_and_fwhm(analysis: xr.Dataset) -> Figure:
    """Fig. 4: normalised profiles vs the model Gaussian, and FWHM vs distance for each b.

    Uses ``profile`` (b, z) of the scattered fluence, ``profile_distance`` (b), ``profile_model_sigma``
    (b); the FWHM curves with their ``_low`` / ``_high`` bounds: ``fwhm_radial_slice`` and
    ``fwhm_radial_fluence`` (the radial estimators' core FWHM, jackknife bands), ``fwhm`` /
    ``fwhm_scattered`` (the slab estimators, bootstrap bands); ``model_fwhm_shifted`` and
    ``model_fwhm_unshifted`` (b, x).
    """
    fig, axes = plt.subplots(2, 3, figsize=(17, 9), layout="constrained")
    left = axes[0, 0]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    z = analysis["z"].values
    for i, b in enumerate(analysis["b"].values):
        colour = colours[i % len(colours)]
        profile = analysis["profile"].sel(b=b).values
        peak = np.nanmax(profile) if np.any(np.isfinite(profile)) else np.nan
        sigma = float(analysis["profile_model_sigma"].sel(b=b))
        distance = float(analysis["profile_distance"].sel(b=b))
        if np.isfinite(peak) and peak > 0:
            left.plot(z, profile / peak, color=colour, label=f"MC, {_b_label(b)}, x = {distance:g} mm")
        if np.isfinite(sigma) and sigma > 0:
            left.plot(z, np.exp(-0.5 * (z / sigma) ** 2), "--", color=colour, lw=1, label="model Gaussian")
    left.set_xlabel("z [mm]")
    left.set_ylabel("normalised profile")
    left.set_xlim(-150, 150)
    left.set_title("scattered-fluence profile vs the Gaussian of the predicted width", fontsize=10)
    left.legend(fontsize=7)
    _fwhm_panel(
        axes[0, 1],
        analysis,
        "fwhm_radial_slice",
        "core FWHM, radial slice (the default; band: 95 % jackknife)",
    )
    _fwhm_panel(
        axes[0, 2], analysis, "fwhm_radial_fluence", "core FWHM, radial fluence (no direction filter)"
    )
    _fwhm_panel(axes[1, 1], analysis, "fwhm", "naive FWHM, slab slice (the paper's literal estimator)")
    _fwhm_panel(axes[1, 2], analysis, "fwhm_scattered", "naive FWHM, slab scattered fluence")
    axes[1, 0].axis("off")
    return fig


def figure_attenuation(analysis: xr.Dataset) -> Figure:
    """Fig. 5: axial energy density, linear and log, with exp(-c s) and the fitted exp(-c_eff s).

    Uses ``axis`` (b, axis_x) normalised to 1 at the first bin, ``extinction``, ``c_eff`` (b).
    """
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4), layout="constrained")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    x = analysis["axis_x"].values
    for i, b in enumerate(analysis["b"].values):
        colour = colours[i % len(colours)]
        energy = analysis["axis"].sel(b=b).values
        c = float(analysis["extinction"].sel(b=b))
        c_eff = float(analysis["c_eff"].sel(b=b))
        for ax in axes:
            ax.plot(x, energy, color=colour, label=f"MC, {_b_label(b)}")
            ax.plot(x, np.exp(-c * x), ":", color=colour, lw=1)
            if np.isfinite(c_eff):
                ax.plot(x, np.exp(-c_eff * x), "--", color=colour, lw=1, label=f"exp(-{c_eff / c:.2f} c s)")
    axes[0].plot([], [], "k:", lw=1, label="exp(-c s)")
    axes[1].set_yscale("log")
    positive = analysis["axis"].values[analysis["axis"].values > 0]
    if positive.size:
        axes[1].set_ylim(max(positive.min(), 1e-8), 2.0)
    for ax, scale in zip(axes, ("linear", "log"), strict=True):
        ax.set_xlabel("s, distance along the beam axis [mm]")
        ax.set_ylabel("axial energy density (normalised)")
        ax.set_title(f"attenuation along the axis ({scale})")
    axes[0].legend(fontsize=7)
    return fig


def figure_convergence(analysis: xr.Dataset) -> Figure:
    """Relative standard error of each radial width vs photons, one panel per checked distance
    (``convergence_rel_error`` (b, statistic, distance, photons), ``convergence_seconds`` (b, photons)),
    with the 1/sqrt(N) slope for reference."""
    distances = analysis["distance"].values
    fig, axes = plt.subplots(1, len(distances), figsize=(5 * len(distances), 4.4), layout="constrained")
    axes = np.atleast_1d(axes)
    photons = analysis["photons"].values
    styles = ["o-", "s--", "^-.", "v:"]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, d in zip(axes, distances, strict=True):
        for i, b in enumerate(analysis["b"].values):
            for j, stat in enumerate(analysis["statistic"].values):
                error = 100 * analysis["convergence_rel_error"].sel(b=b, statistic=stat, distance=d).values
                label = f"{stat}, {_b_label(b)}" if ax is axes[0] else None
                ax.loglog(
                    photons, error, styles[j % len(styles)], color=colours[i % len(colours)], label=label
                )
        ax.loglog(
            photons,
            10.0 * np.sqrt(photons[0] / photons),
            "k:",
            lw=1,
            label="1/sqrt(N)" if ax is axes[0] else None,
        )
        ax.set_xlabel("photons")
        ax.set_title(f"x = {d:g} mm", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("relative standard error [%]")
    axes[0].legend(fontsize=6, ncol=2)
    fig.suptitle(
        "Radial widths (first collisions left out): error vs photons, from the spread over groups of seed "
        "batches (the largest size has only 2 groups: its point is uncertain by about 70 %; "
        "tests/runs/test_radial_convergence.py measures the slope with 32-256 groups)",
        fontsize=10,
    )
    return fig


def figure_references(analysis: xr.Dataset) -> Figure:
    """FWHM of the scattered fluence from both Monte Carlo references (``reference_fwhm`` with
    ``_low`` / ``_high``, dims engine, b, x), one panel per b."""
    bs = analysis["b"].values
    fig, axes = plt.subplots(1, len(bs), figsize=(4.2 * len(bs), 3.8), layout="constrained", squeeze=False)
    x = analysis["x"].values
    for ax, b in zip(axes[0], bs, strict=True):
        for engine, style in zip(analysis["engine"].values, ("-", "--"), strict=False):
            curve = analysis.sel(b=b, engine=engine)
            ax.fill_between(x, curve["reference_fwhm_low"], curve["reference_fwhm_high"], alpha=0.25, lw=0)
            ax.plot(x, curve["reference_fwhm"], style, label=f"{engine} engine")
        ax.set_title(_b_label(b), fontsize=10)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("FWHM of the scattered fluence [mm]")
        ax.legend(fontsize=7)
    fig.suptitle("The two Monte Carlo references (band: 95 % bootstrap interval)")
    return fig


def figure_side_views(analysis: xr.Dataset) -> Figure:
    """Fig. 1 analog: side views at rising b (``fig1_side_view`` (fig1_b, view_z, view_x), log scale),
    and the volpath spot check (``volpath_strip`` vs ``tracer_strip``, central row along x)."""
    bs = analysis["fig1_b"].values
    fig = plt.figure(figsize=(3.6 * len(bs), 7.2), layout="constrained")
    grid = fig.add_gridspec(2, len(bs), height_ratios=[1.2, 1])
    x, z = analysis["view_x"].values, analysis["view_z"].values
    for i, b in enumerate(bs):
        ax = fig.add_subplot(grid[0, i])
        image = analysis["fig1_side_view"].sel(fig1_b=b).values
        positive = image[image > 0]
        if positive.size:
            norm = LogNorm(vmin=positive.max() * 1e-3, vmax=positive.max())
            ax.pcolormesh(x, z, np.where(image > 0, image, np.nan), norm=norm, cmap="inferno")
        ax.set_facecolor("black")
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("z [mm]" if i == 0 else "")
        ax.set_title(_b_label(b), fontsize=10)
    fig.suptitle("Side views of the laser in the tank at rising b (log scale, each image to its own maximum)")
    ax = fig.add_subplot(grid[1, :])
    middle = analysis.sizes["strip_z"] // 2
    strip_x = analysis["strip_x"].values
    ax.semilogy(strip_x, analysis["tracer_strip"].values[middle], "o-", label="custom light tracer")
    ax.semilogy(strip_x, analysis["volpath_strip"].values[middle], "s--", label="Mitsuba volpath")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("radiance per unit launched power")
    ax.set_title("volpath spot check (5 mm beam, b = 0.05 /mm, 4 mm pixels): central row", fontsize=10)
    ax.legend(fontsize=8)
    return fig


ALL_FIGURES = {
    "fig3_slice": figure_slice,
    "fig4_profiles_fwhm": figure_profiles_and_fwhm,
    "fig5_attenuation": figure_attenuation,
    "convergence": figure_convergence,
    "references": figure_references,
    "fig1_side_views": figure_side_views,
}
