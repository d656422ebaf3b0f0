"""The sweep file: structure and type errors at load time, invalid points reported per point."""

import pytest

from mspsf.runs.sweep_spec import load_sweep, parse_sweep

GRID = """
batches = 2
distances = [10.0, 30.0]
[fixed]
length = 40.0
photons = 1000
[grid]
g = [0.5, 0.9]
b = [0.1, 0.2, 0.4]
"""


def test_grid_dims_follow_the_canonical_order_and_points_are_c_ordered():
    spec = parse_sweep(GRID)
    assert spec.dims == ("b", "g")  # b before g whatever the file's order
    assert spec.shape == (3, 2)
    points = spec.points()
    assert [p.index for p in points[:3]] == [(0, 0), (0, 1), (1, 0)]
    assert points[1].params["b"] == 0.1 and points[1].params["g"] == 0.9
    assert points[1].params["length"] == 40.0 and points[1].params["a"] == 0.0003  # fixed and default


def test_points_list_has_one_point_dimension():
    spec = parse_sweep("batches = 2\n[[points]]\nb = 0.1\n[[points]]\nb = 0.3\ng = 0.7\nphase = 'hg'\n")
    assert spec.dims == ("point",) and spec.shape == (2,)
    assert spec.swept == ("b", "g", "phase")
    assert spec.points()[0].params["g"] == 0.9  # the default where a point does not say


def test_example_sweep_loads_and_covers_the_issue_range():
    from pathlib import Path

    spec = load_sweep(Path(__file__).resolve().parents[2] / "examples" / "sweep_b_g.toml")
    assert min(spec.grid["b"]) == 0.01 and max(spec.grid["b"]) == 1.0
    assert min(spec.grid["g"]) == 0.5 and max(spec.grid["g"]) == 0.95
    assert spec.invalid_points() == []


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("batches = 2\ncolour = 1\n[grid]\nb = [0.1]", "colour is not a known key"),
        ("batches = 2\n[grid]\nb = [0.1]\nc = [1.0]", r"grid.c is not a known key; valid keys of \[grid\]"),
        ("batches = 2\n[grid]\nb = ['x']", r"grid.b = 'x' is not valid; expected a finite number"),
        ("batches = 2\n[grid]\nb = 0.1", r"grid.b = 0.1 is not valid; expected a non-empty list"),
        ("batches = 2\n[grid]\nb = [0.1, 0.1]", "repeats a value"),
        ("batches = 1\n[grid]\nb = [0.1]", r"batches = 1 is not valid; expected an integer >= 2"),
        ("batches = 2\n[fixed]\nphase = 'rayleigh'\n[grid]\nb = [0.1]", "valid: hg, isotropic"),
        ("batches = 2\n[fixed]\nphotons = 1.5\n[grid]\nb = [0.1]", "fixed.photons = 1.5 is not valid"),
        ("batches = 2", "exactly one of"),
        ("batches = 2\ndistances = [-1.0]\n[grid]\nb = [0.1]", "distances"),
        ("batches = 2\nmax_angle = 200\n[grid]\nb = [0.1]", "max_angle = 200.0 is not valid"),
        ("batches = [", "not valid TOML"),
        ("batches = 2\nengine = 'pbrt'\n[grid]\nb = [0.1]", "engine = 'pbrt' is not valid; valid: custom"),
        ("batches = 2\n[grid]\nb = [0.1]\n[analysis]\ntransport = 1", "analysis.transport = 1 is not valid"),
        ("batches = 2\n[grid]\nb = [0.1]\n[analysis]\nn_resamples = 50", "no longer an option: the"),
    ],
)
def test_bad_files_raise_a_value_error_naming_the_key(text, match):
    with pytest.raises(ValueError, match=match):
        parse_sweep(text)


def test_missing_file_is_a_value_error(tmp_path):
    with pytest.raises(ValueError, match="cannot be read"):
        load_sweep(tmp_path / "nope.toml")


def test_physically_invalid_points_are_listed_not_raised():
    spec = parse_sweep(
        "batches = 2\n[fixed]\nwidth = 200.0\nheight = 200.0\n[grid]\nb = [0.0, 0.2]\ng = [0.9, 1.0]"
    )
    bad = {p.index: message for p, message in spec.invalid_points()}
    assert set(bad) == {(0, 0), (0, 1), (1, 1)}
    assert "b = 0.0 is not valid" in bad[(0, 0)]
    assert "g = 1.0 is outside the valid range -1 < g < 1" in bad[(1, 1)]
    spec.run_spec(spec.points()[2])  # b = 0.2, g = 0.9 builds


def test_engine_key_reaches_every_run_and_the_sweep_key():
    custom, mitsuba = parse_sweep(GRID), parse_sweep('engine = "mitsuba"\n' + GRID)
    assert custom.engine == "custom" and mitsuba.engine == "mitsuba"
    assert {mitsuba.run_spec(p).engine for p in mitsuba.points()} == {"mitsuba"}
    assert custom.to_dict() != mitsuba.to_dict()  # so the stores of the two sweeps never mix
