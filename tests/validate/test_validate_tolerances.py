"""Tolerance files and the regression check."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from mspsf.validate import (
    Estimate,
    Source,
    Tolerance,
    all_passed,
    check,
    load_tolerances,
    quantity_name,
    summarize,
    tolerances_from_measured,
    write_tolerances,
)

SRC = Source("2025-01-07-dense", 30_000_000, "2025-01-07", "0.1.0+gabc123def456")


def reference() -> dict[str, Tolerance]:
    names = {
        "s0": (quantity_name("s0", b=0.4611), 8.0, 0.5, 0.0, "mean free paths"),
        "k": (quantity_name("k", b=0.4611), 0.6667, 0.0, 0.05, "1"),
        "ratio": (quantity_name("c_eff_over_c", b=0.4611), 0.45, 0.02, 0.0, "1"),
        "fwhm": (quantity_name("fwhm", b=0.4611, x=50.0), 12.3, 0.1, 0.03, "mm"),
    }
    return {
        name: Tolerance(name, ref, abs_tol=a, rel_tol=r, unit=unit, source=SRC)
        for name, ref, a, r, unit in names.values()
    }


def measured_equal(tol: dict[str, Tolerance]) -> dict[str, Estimate]:
    return {name: Estimate(t.reference, t.reference - 0.01, t.reference + 0.01) for name, t in tol.items()}


def test_equal_to_the_reference_passes() -> None:
    tol = reference()
    results = check(measured_equal(tol), tol)
    assert [r.status for r in results] == ["pass"] * 4 and all_passed(results)
    assert all(r.deviation == 0.0 and r.resolved for r in results)
    assert summarize(results).startswith("4 checked: 4 pass")


def test_tolerance_is_the_larger_of_absolute_and_relative() -> None:
    tol = reference()
    assert tol["fwhm[b=0.4611,x=50]"].tolerance == pytest.approx(0.369)  # 3 % of 12.3 > 0.1
    assert tol["s0[b=0.4611]"].tolerance == 0.5
    fwhm_name = "fwhm[b=0.4611,x=50]"
    inside = check({fwhm_name: 12.3 + 0.36}, {fwhm_name: tol[fwhm_name]})[0]
    outside = check({fwhm_name: 12.3 - 0.38}, {fwhm_name: tol[fwhm_name]})[0]
    assert inside.passed and not outside.passed


def test_perturbed_result_fails_and_names_the_quantity() -> None:
    tol = reference()
    measured = measured_equal(tol)
    measured["k[b=0.4611]"] = Estimate(0.75, 0.74, 0.76, level=0.95, method="bootstrap-percentile")
    results = {r.name: r for r in check(measured, tol)}
    bad = results["k[b=0.4611]"]
    assert bad.status == "fail" and not bad.passed
    assert "REGRESSION k[b=0.4611]" in bad.message and "0.6667" in bad.message
    assert SRC.run_id in bad.message and "30,000,000 photons" in bad.message
    assert bad.deviation == pytest.approx(0.75 - 0.6667)
    assert not all_passed(list(results.values()))
    assert "REGRESSION k[b=0.4611]" in summarize(list(results.values()))


def test_nan_fails_with_its_reason() -> None:
    tol = reference()
    measured = measured_equal(tol)
    measured["s0[b=0.4611]"] = Estimate.failed("too few points: 2 distances with a usable FWHM")
    r = {r.name: r for r in check(measured, tol)}["s0[b=0.4611]"]
    assert r.status == "nan" and not r.passed and "too few points" in r.message
    plain_nan = check({"s0[b=0.4611]": float("nan")}, {"s0[b=0.4611]": tol["s0[b=0.4611]"]})[0]
    assert plain_nan.status == "nan"


def test_missing_on_either_side_is_reported() -> None:
    tol = reference()
    measured = measured_equal(tol)
    del measured["c_eff_over_c[b=0.4611]"]
    measured["s0[b=0.2]"] = Estimate(7.5)
    results = check(measured, tol)
    by = {r.name: r for r in results}
    assert (
        by["c_eff_over_c[b=0.4611]"].status == "missing" and "MISSING" in by["c_eff_over_c[b=0.4611]"].message
    )
    assert by["s0[b=0.2]"].status == "unreferenced" and "UNREFERENCED s0[b=0.2]" in by["s0[b=0.2]"].message
    assert len(results) == 5 and not all_passed(results)
    measured["c_eff_over_c[b=0.4611]"] = 0.45
    assert all_passed(check(measured, tol), allow_unreferenced=True)
    assert not all_passed(check(measured, tol))


def test_noisy_measurement_is_flagged_but_decided_by_its_value() -> None:
    tol = {"s0[b=0.4611]": reference()["s0[b=0.4611]"]}
    wide = Estimate(8.1, 6.0, 10.2, level=0.95, method="bootstrap-percentile")
    r = check({"s0[b=0.4611]": wide}, tol)[0]
    assert r.passed and not r.resolved and "too noisy" in r.message


def test_write_load_round_trip(tmp_path: Path) -> None:
    tol = reference()
    path = tmp_path / "tolerances.toml"
    write_tolerances(path, tol)
    text = path.read_text()
    assert "[source]" in text and 'run_id = "2025-01-07-dense"' in text
    assert load_tolerances(path) == tol
    assert [r.status for r in check(measured_equal(tol), path)] == ["pass"] * 4


def test_per_quantity_sources_round_trip(tmp_path: Path) -> None:
    other = Source("2025-02-01-thin", 10**8, "2025-02-01", "0.1.0+g000000000000", note="cuda backend")
    tol = reference()
    tol["s0[b=0.4611]"] = Tolerance("s0[b=0.4611]", 8.0, abs_tol=0.5, unit="mean free paths", source=other)
    path = tmp_path / "t.toml"
    write_tolerances(path, tol)
    loaded = load_tolerances(path)
    assert loaded == tol and loaded["s0[b=0.4611]"].source.note == "cuda backend"


def test_hand_written_file_with_default_source_and_toml_date(tmp_path: Path) -> None:
    path = tmp_path / "t.toml"
    path.write_text(
        """
format = 1
[source]
run_id = "r1"
photons = 1000000
date = 2025-01-07
code_version = "0.1.0"

[quantities."fwhm[b=0.4611,x=50]"]
reference = 12.3
rel_tol = 0.03
unit = "mm"
"""
    )
    t = load_tolerances(path)["fwhm[b=0.4611,x=50]"]
    assert t.source == Source("r1", 1_000_000, "2025-01-07", "0.1.0") and t.abs_tol == 0.0


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        ('[quantities."s0"]\nabs_tol = 0.5\n', "no 'reference'"),
        ('[quantities."s0"]\nreference = 8.0\n', "neither"),
        ('[quantities."s0"]\nreference = 8.0\nabs_tol = -1.0\n', "negative"),
        ('[quantities."s0"]\nreference = 0.0\nrel_tol = 0.1\n', "tolerance is zero"),
        ('[quantities."s0"]\nreference = nan\nabs_tol = 0.1\n', "not finite"),
        ('[quantities."s0"]\nreference = 8.0\nabs_tol = 0.1\ntol = 3\n', "unknown keys"),
        ("format = 2\n", "format"),
        ('[source.extra]\nx = 1\n[quantities."s0"]\nreference = 8.0\nabs_tol = 0.1\n', "unknown keys"),
    ],
)
def test_bad_files_raise_naming_the_problem(tmp_path: Path, body: str, needle: str) -> None:
    path = tmp_path / "bad.toml"
    header = '[source]\nrun_id = "r"\nphotons = 1\ndate = "d"\ncode_version = "v"\n'
    path.write_text(body + header if body.startswith("format") else header + body)
    with pytest.raises(ValueError, match=needle):
        load_tolerances(path)


def test_missing_source_raises(tmp_path: Path) -> None:
    path = tmp_path / "nosource.toml"
    path.write_text('[quantities."s0"]\nreference = 8.0\nabs_tol = 0.5\n')
    with pytest.raises(ValueError, match="no source"):
        load_tolerances(path)


def test_tolerances_from_measured() -> None:
    measured = {
        "s0[b=0.4611]": Estimate(8.1, 7.8, 8.4),
        "k[b=0.4611]": Estimate(0.66, 0.65, 0.67),
        "fwhm[b=0.4611,x=50]": 12.3,
    }
    tol = tolerances_from_measured(
        measured, source=SRC, abs_tol={"s0": 0.2}, rel_tol={"k": 0.05, "fwhm": 0.03}, interval_factor=2.0
    )
    assert tol["s0[b=0.4611]"].tolerance == pytest.approx(0.6)  # 2 x half-width 0.3 > 0.2
    assert tol["k[b=0.4611]"].tolerance == pytest.approx(0.033)
    assert tol["fwhm[b=0.4611,x=50]"].unit == "mm" and tol["s0[b=0.4611]"].unit == "mean free paths"
    assert all_passed(check(measured, tol))
    with pytest.raises(ValueError, match="NaN in the reference run"):
        tolerances_from_measured({"s0[b=1]": Estimate.failed("empty")}, source=SRC, abs_tol=1.0)


def test_quantity_names() -> None:
    assert quantity_name("s0", b=0.4611) == "s0[b=0.4611]"
    assert quantity_name("fwhm", b=0.1, x=50) == "fwhm[b=0.1,x=50]"
    with pytest.raises(ValueError, match="name"):
        quantity_name("s0[b]")
    assert math.isnan(check({}, {"s0": reference()["s0[b=0.4611]"]})[0].deviation)
