"""The sweep maps, drawn from a dataset assembled from made-up point results (no simulation)."""

import numpy as np
import pytest
import xarray as xr

from mspsf.reports.sweep_figures import (
    figure_fit_maps,
    figure_fwhm_error_maps,
    figure_point_results,
    figure_theory_maps,
    fit_resolved,
    map_dims,
    theory_verdicts,
    write_sweep_figures,
)
from mspsf.runs.sweep import VARIABLES, assemble
from mspsf.runs.sweep_spec import parse_sweep

SPEC = (
    "batches = 2\ndistances = [60.0, 120.0]\n[grid]\nb = [0.01, 0.1, 1.0]\ng = [0.5, 0.9]\na = [0.0, 0.001]"
)


def _point(rng, distances):
    data = {}
    for name, (has_distance, text, _, _) in VARIABLES.items():
        if name == "error":
            continue
        shape = (distances.size,) if has_distance else ()
        value = np.full(shape, "", dtype=object) if text else rng.uniform(-0.3, 0.3, shape)
        data[name] = (("distance",) if has_distance else (), value)
    return xr.Dataset(data, coords={"distance": distances})


@pytest.fixture(scope="module")
def sweep():
    spec = parse_sweep(SPEC)
    rng = np.random.default_rng(0)
    distances = np.array(spec.distances)
    results = {p.index: _point(rng, distances) for p in spec.points() if p.index[0] > 0}
    results[(1, 1, 0)]["s0"] = np.nan  # a fit that failed with a reason
    errors = {p.index: "ValueError: bad" for p in spec.points() if p.index[0] == 0}
    return assemble(spec, results, errors)


def test_maps_use_the_first_two_varying_dimensions(sweep):
    assert map_dims(sweep) == ("b", "g", {"a": 0})


def test_figures_draw_and_mark_the_good_cells(sweep, tmp_path):
    fig = figure_fwhm_error_maps(sweep)
    assert len(fig.axes) == 3  # two distances and the colour bar
    frames = [p for p in fig.axes[0].patches if p.get_edgecolor()[1] > 0.5]
    good = (np.abs(sweep["fwhm_rel_error"].isel(a=0, distance=0).values) < 0.1).sum()
    assert len(frames) == good
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert texts.count("failed") == 2  # b = 0.01 at both g
    assert "a = 0" in fig._suptitle.get_text()
    assert "no fit" in [t.get_text() for t in figure_fit_maps(sweep).axes[0].texts]
    paths = write_sweep_figures(sweep, tmp_path)
    assert [p.name for p in paths] == [
        "sweep_fits.png",
        "sweep_fwhm_error.png",
        "sweep_fwhm_scattered_error.png",
        "sweep_fwhm_saa_error.png",
        "sweep_theories.png",
        "sweep_fwhm_transport_error.png",
    ]
    assert all(p.stat().st_size > 1000 for p in paths)
    without = sweep.assign(
        fwhm_scattered_transport_rel_error=sweep["fwhm_scattered_transport_rel_error"] * np.nan
    )
    assert "sweep_fwhm_transport_error.png" not in [
        p.name for p in write_sweep_figures(without, tmp_path / "no")
    ]


def test_a_list_sweep_is_drawn_point_by_point(tmp_path):
    spec = parse_sweep("batches = 2\ndistances = [60.0]\n[[points]]\nb = 0.1\n[[points]]\nb = 0.2\ng = 0.8")
    rng = np.random.default_rng(1)
    ds = assemble(spec, {(1,): _point(rng, np.array(spec.distances))}, {(0,): "ValueError: bad"})
    assert ds["error"].dims == ("point",) and list(ds["b"].values) == [0.1, 0.2]
    with pytest.raises(ValueError, match="no grid to map"):
        map_dims(ds)
    fig = figure_point_results(ds)
    labels = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert labels == ["b=0.1\ng=0.9\nfailed", "b=0.2\ng=0.8"]
    s0_points = fig.axes[0].lines[0].get_ydata()
    assert np.isnan(s0_points[0]) and s0_points[1] == pytest.approx(float(ds["s0"].values[1]))
    assert [p.name for p in write_sweep_figures(ds, tmp_path)] == ["sweep_points.png"]
    with pytest.raises(ValueError, match="list sweep"):
        figure_point_results(assemble(parse_sweep(SPEC), {}, {}))


def test_theory_verdicts_name_the_theories_within_ten_percent(sweep):
    ds = sweep.copy(deep=True)
    point = {"b": 1, "g": 0, "a": 0}
    ds["fwhm_scattered_mc"][point] = 20.0
    ds["fwhm_scattered_mc_low"][point] = 19.0
    ds["fwhm_scattered_mc_high"][point] = 21.0
    cases = [((0.05, 0.05), 4), ((0.05, 0.2), 2), ((-0.3, 0.09), 3), ((0.11, -0.11), 1)]
    for (paper, saa), expected in cases:
        ds["fwhm_scattered_rel_error"][point] = paper
        ds["fwhm_saa_rel_error"][point] = saa
        assert int(theory_verdicts(ds, "scattered-fluence FWHM")[point][0]) == expected
    ds["fwhm_scattered_mc_high"][point] = 24.0  # half-width 2.5 > 10 %: unresolved
    assert int(theory_verdicts(ds, "scattered-fluence FWHM")[point][0]) == 0
    ds["fwhm_scattered_mc_high"][point] = 21.0
    ds["fwhm_scattered_mc"][point] = 2.0  # narrower than 3 bins: unresolved
    assert int(theory_verdicts(ds, "scattered-fluence FWHM")[point][0]) == 0
    texts = [t.get_text() for t in figure_theory_maps(ds).axes[0].texts]
    assert texts.count("failed") == 2


def _set_fit(ds, point, name, value, low, high):
    for suffix, v in (("", value), ("_low", low), ("_high", high)):
        ds[f"{name}{suffix}"][point] = v


def test_an_unresolved_fit_is_flagged_not_printed_as_a_number(sweep):
    """Issue 26, item 9: a 2-point sweep at 1e5 photons printed k = 63.95 and s0 = -121.7 (interval
    [-1237, 1365]) as plain numbers. Unresolved cells say so with their interval, are grey and stay out
    of the colour scale; a resolved cell shows its value and 95 % half-width."""
    ds = sweep.copy(deep=True)
    nonsense, fitted, loose = {"b": 1, "g": 0, "a": 0}, {"b": 2, "g": 1, "a": 0}, {"b": 2, "g": 0, "a": 0}
    _set_fit(ds, nonsense, "s0", -121.7, -1237.0, 1365.0)
    _set_fit(ds, nonsense, "k", 63.95, -300.0, 428.0)
    _set_fit(ds, fitted, "s0", 7.6, 7.0, 8.2)
    _set_fit(ds, fitted, "k", 0.39, 0.35, 0.43)
    _set_fit(ds, loose, "k", 0.39, 0.06, 0.72)  # the report's claims call this unresolved too
    s0_axis, k_axis = figure_fit_maps(ds).axes[:2]
    s0_texts = [t.get_text() for t in s0_axis.texts]
    assert "unresolved\n[-1.24e+03, 1.36e+03]" in s0_texts
    assert not any("-121.7" in text for text in s0_texts)
    assert "7.6\n±0.6" in s0_texts
    k_texts = [t.get_text() for t in k_axis.texts]
    assert "unresolved\n[-300, 428]" in k_texts and not any("63.9" in text for text in k_texts)
    assert "0.39\n±0.04" in k_texts and "unresolved\n[0.06, 0.72]" in k_texts
    s0_mesh = s0_axis.collections[0]
    assert s0_mesh.norm.vmin > -121.7 and s0_mesh.norm.vmax < 1365.0
    assert np.ma.getmaskarray(s0_mesh.get_array()).reshape(2, 3)[0, 1]  # (g = 0.5, b = 0.1): grey


@pytest.mark.parametrize(
    ("name", "low", "high", "expected"),
    [
        ("s0", 7.25, 8.8, True),  # half-width 0.775 mfp, under 10 % of the paper's 8
        ("s0", 7.0, 8.9, False),  # half-width 0.95 mfp
        ("s0", -0.5, 0.5, True),  # s0 may be 0 or negative
        ("k", 0.5, 0.63, True),  # half-width 0.065 < 0.0667
        ("k", 0.5, 0.64, False),
        ("k", -0.01, 0.1, False),  # k's interval reaches 0
        ("k", 0.5, np.nan, False),  # no interval
        ("c_eff_over_c", 0.30, 0.38, True),  # half-width 0.04 < 0.045
        ("c_eff_over_c", 0.30, 0.40, False),
    ],
)
def test_fit_resolved_as_the_reports_claims(sweep, name, low, high, expected):
    ds = sweep.copy(deep=True)
    point = {"b": 1, "g": 0, "a": 0}
    _set_fit(ds, point, name, (low + high) / 2 if np.isfinite(high) else low, low, high)
    assert bool(fit_resolved(ds, name)[point]) is expected


@pytest.mark.parametrize("draw", [figure_fit_maps, figure_fwhm_error_maps, figure_theory_maps])
def test_the_title_fits_in_the_figure(sweep, draw):
    """The trial: the fit maps' one-line title was cut at both edges of a two-point sweep's figure."""
    for ds in (sweep, sweep.isel(b=[0, 1], g=[0])):
        fig = draw(ds)
        fig.canvas.draw()
        box = fig._suptitle.get_window_extent()
        assert box.x0 >= 0 and box.x1 <= fig.bbox.width, (draw.__name__, box, fig.bbox.width)
