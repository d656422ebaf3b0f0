"""The validation report's figures (issue 26, item 8), drawn from a made-up analysis dataset (no simulation).

The dataset has the variables and dimensions of the one :mod:`mspsf.runs.validation` stores; its curves
are smooth shapes with the measured scales of a quick-default run (c_eff / c 0.90, 0.51, 0.33, 0.30 at
b = 0.05, 0.1, 0.2, 0.4611 /mm), and its images carry known standard errors, so what each figure must
show or hide is known in advance. The tests assert on the figure objects: axes with data, colour bars
with units, legends outside every axes, titles inside the figure, error bars, bands not below 0.
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from matplotlib.collections import PolyCollection
from matplotlib.container import ErrorbarContainer

from mspsf.reports.figures import (
    ALL_FIGURES,
    CAPTIONS,
    MAX_PIXEL_ERROR,
    figure_attenuation,
    figure_convergence,
    figure_profiles_and_fwhm,
    figure_references,
    figure_side_views,
    figure_slice,
    side_view_images,
)
from mspsf.runs.radial_validation import QUANTITY_PREFIX, radial_convergence


@pytest.fixture(scope="module")
def figures(analysis):
    drawn = {name: draw(analysis) for name, draw in ALL_FIGURES.items()}
    for figure in drawn.values():
        figure.canvas.draw()  # lays out (constrained) so that extents are final
    return drawn


def _data_axes(figure):
    return [ax for ax in figure.axes if not hasattr(ax, "_colorbar")]


def _legends(figure):
    """Every legend of the figure: its axes', its own and its subfigures'."""
    legends = [ax.get_legend() for ax in figure.axes if ax.get_legend() is not None]
    stack = [figure]
    while stack:
        current = stack.pop()
        legends += current.legends
        stack += current.subfigs
    return legends


def _titles(figure):
    texts = [ax.title for ax in figure.axes] + [ax._left_title for ax in figure.axes]
    stack = [figure]
    while stack:
        current = stack.pop()
        texts += [current._suptitle] if current._suptitle is not None else []
        stack += current.subfigs
    return [t for t in texts if t.get_text()]


def test_the_paper_figures_come_first_in_the_papers_order():
    assert list(ALL_FIGURES)[:4] == [
        "fig1_side_views",
        "fig3_slice",
        "fig4_profiles_fwhm",
        "fig5_attenuation",
    ]
    assert set(CAPTIONS) == set(ALL_FIGURES)
    for name, (title, caption) in CAPTIONS.items():
        assert "_" not in title and title.lower() != name and len(caption) > 100, name  # not the file name
        assert "tally" in caption or "tallies" in caption, name  # says which tally it shows


def test_no_axes_without_data(figures):
    for name, figure in figures.items():
        empty = [ax.get_title() for ax in _data_axes(figure) if not ax.has_data()]
        assert not empty, (name, empty)


def test_legends_lie_outside_every_axes(figures):
    for name, figure in figures.items():
        renderer = figure.canvas.get_renderer()
        boxes = [ax.get_tightbbox(renderer) for ax in _data_axes(figure)]
        for legend in _legends(figure):
            extent = legend.get_window_extent(renderer)
            assert not any(extent.overlaps(box) for box in boxes), (
                name,
                [t.get_text() for t in legend.texts],
            )


def test_no_legend_repeats_a_label(figures):
    for name, figure in figures.items():
        for legend in _legends(figure):
            labels = [t.get_text() for t in legend.texts]
            assert len(labels) == len(set(labels)), (name, labels)


def test_titles_fit_inside_the_figure(figures):
    for name, figure in figures.items():
        renderer = figure.canvas.get_renderer()
        width, height = figure.bbox.width, figure.bbox.height
        for text in _titles(figure):
            box = text.get_window_extent(renderer)
            assert box.x0 >= 0 and box.x1 <= width and box.y1 <= height, (name, text.get_text())


def test_images_have_colour_bars_with_units(figures):
    for name, unit in (("fig1_side_views", "[1/(mm^2 sr)]"), ("fig3_slice", "[1/mm^3 per photon]")):
        bars = [ax for ax in figures[name].axes if hasattr(ax, "_colorbar")]
        assert bars, name
        assert all(unit in bar.get_ylabel() for bar in bars), (name, [bar.get_ylabel() for bar in bars])


def test_the_slice_hides_unresolved_pixels(analysis):
    """Fig. 3: pixels with a relative standard error above MAX_PIXEL_ERROR are grey (masked) and the
    colour scale starts at the faintest resolved pixel, not at a fixed fraction of the peak."""
    figure = figure_slice(analysis)
    values = analysis["slice_image"].values
    resolved = (values > 0) & (analysis["slice_image_stderr"].values <= MAX_PIXEL_ERROR * values)
    assert 0 < resolved.sum() < resolved.size
    for ax, panel in zip(_data_axes(figure), range(analysis.sizes["b"]), strict=True):
        mesh = ax.collections[0]
        masked = np.ma.getmaskarray(mesh.get_array()).reshape(values[panel].shape)
        assert np.array_equal(masked, ~resolved[panel])
        assert mesh.norm.vmin == pytest.approx(values[resolved].min())  # one scale over every panel


def test_side_views_are_shown_in_the_smallest_block_that_resolves_them(analysis):
    """Uniform views whose pixels have a 45 % standard error (1.27 per batch, 8 batches): unresolved in
    single pixels, resolved in 2 x 2 blocks (22 %)."""
    rng = np.random.default_rng(11)
    views = analysis["fig1_side_view_batches"]
    noisy = analysis.assign(
        fig1_side_view_batches=(views.dims, 1e-6 * (1 + 1.27 * rng.standard_normal(views.shape)))
    )
    block, images = side_view_images(noisy)
    assert block == 2
    assert images[0].shape == (50, 46) and all(image.count() > 0.5 * image.size for image in images)
    assert "4 mm pixels" in figure_side_views(noisy).subfigs[0]._suptitle.get_text()


def test_side_views_share_one_scale_and_leave_out_unresolved_views(analysis):
    figure = figure_side_views(analysis)
    views = [ax for ax in _data_axes(figure) if ax.collections and ax.get_aspect() == 1.0]
    assert len(views) == 4  # b = 0.01 /mm has no resolved pixel
    assert len({(ax.collections[0].norm.vmin, ax.collections[0].norm.vmax) for ax in views}) == 1
    assert "b = 0.01 /mm: no pixel resolved" in figure.subfigs[0]._suptitle.get_text()


def test_the_volpath_ratio_has_error_bars_and_the_judged_interval(analysis):
    figure = figure_side_views(analysis)
    ratio_axis = next(ax for ax in figure.axes if ax.get_ylabel() == "volpath / tracer")
    (bars,) = [c for c in ratio_axis.containers if isinstance(c, ErrorbarContainer)]
    segments = bars.lines[2][0].get_segments()
    assert len(segments) == analysis.sizes["strip_x"]
    assert all(segment[1][1] > segment[0][1] for segment in segments)  # a bar of non-zero length
    band = next(p for p in ratio_axis.patches if "judged" in p.get_label())
    assert band.get_path().get_extents().transformed(band.get_transform()).height > 0


def test_bands_do_not_go_below_zero(analysis):
    for figure in (figure_references(analysis), figure_profiles_and_fwhm(analysis)):
        bands = [c for ax in figure.axes for c in ax.collections if isinstance(c, PolyCollection)]
        assert bands
        assert min(path.vertices[:, 1].min() for band in bands for path in band.get_paths()) >= 0.0


def test_the_linear_attenuation_panel_has_data_across_its_range(analysis):
    """Fig. 5's linear panel: some MC curve is above 5 % of the panel's height over its right half."""
    linear = figure_attenuation(analysis).axes[0]
    x_low, x_high = linear.get_xlim()
    top = linear.get_ylim()[1]
    for position in np.linspace((x_low + x_high) / 2, x_high, 5):
        heights = [np.interp(position, *line.get_data()) for line in linear.lines if len(line.get_xdata())]
        assert max(heights) > 0.05 * top, position


def test_the_convergence_legend_names_the_tables_statistics(analysis):
    """The convergence data are named as the tables name the widths (``fwhm_core``, not the internal
    ``fwhm_smooth``), and the legend shows those names."""
    rng = np.random.default_rng(3)
    r = np.arange(0.5, 60.0, 1.0)
    x = np.arange(2.0, 184.0, 4.0)
    profile = np.exp(-0.5 * (r[:, None] / (0.2 * x[None, :])) ** 2)
    tally = profile[None, None] * (1 + 0.05 * rng.standard_normal((8, 2, r.size, x.size)))
    main = xr.Dataset(
        {"radial_slice": (("batch", "order", "r", "x"), tally)},
        coords={"r": r, "x": x},
        attrs={"dr_mm": 1.0, "photons": 8e5, "seconds": 8.0},
    )
    convergence = radial_convergence(main, [60.0, 120.0])
    assert set(convergence["statistic"].values) == set(QUANTITY_PREFIX.values())
    drawn = analysis.drop_vars(["convergence_rel_error", "statistic", "distance", "photons"])
    figure = figure_convergence(xr.merge([drawn, convergence.expand_dims(b=analysis["b"].values)]))
    labels = {t.get_text() for legend in _legends(figure) for t in legend.texts}
    assert set(QUANTITY_PREFIX.values()) <= labels
