"""Reference files and the regression check against them."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from mspsf.validate import (
    Estimate,
    ReferenceEntry,
    Source,
    all_passed,
    check,
    load_reference_file,
    quantity_name,
    summarize,
)
from mspsf.validate.estimate import t_quantile
from mspsf.validate.reference_making import (
    calibration_failures,
    calibration_warnings,
    reference_entries_from_measured,
    write_reference_file,
)
from mspsf.validate.regression import critical_value

SRC = Source("20261215-ref", 30_000_000, "2026-12-15", "0.1.0+gabc123def456")
T7 = t_quantile(0.95, 7)


def est(value: float, stderr: float) -> Estimate:
    """A jackknife-t estimate over 8 batches."""
    return Estimate(
        value, value - T7 * stderr, value + T7 * stderr, stderr=stderr, level=0.95, method="jackknife-t"
    )


def reference() -> dict[str, ReferenceEntry]:
    names = {
        quantity_name("s0", b=0.4611): (6.2, 0.03),
        quantity_name("k", b=0.4611): (0.445, 0.0025),
        quantity_name("c_eff_over_c", b=0.4611): (0.30, 0.0005),
        quantity_name("fwhm", b=0.4611, x=60): (12.3, 0.05),
    }
    return {name: ReferenceEntry(name, ref, se, 7, source=SRC) for name, (ref, se) in names.items()}


def test_equal_to_the_reference_passes() -> None:
    tol = reference()
    results = check({n: est(t.reference, t.stderr) for n, t in tol.items()}, tol, run_dof=7)
    assert [r.status for r in results] == ["pass"] * 4 and all_passed(results)
    assert all(r.deviation == 0.0 and r.score == 0.0 for r in results)
    assert summarize(results).startswith("4 checked: 4 pass")
    assert tol["fwhm[b=0.4611,x=60]"].unit == "mm" and tol["s0[b=0.4611]"].unit == "mean free paths"


def test_the_bound_is_t_star_combined_standard_errors() -> None:
    """t* is the Bonferroni t quantile for 4 entries at the Welch dof (14 for equal errors, 7 dof each);
    just inside passes, just outside fails, and a run with smaller errors is judged more tightly."""
    tol = reference()
    name = "s0[b=0.4611]"
    crit = critical_value(4, 14.0)
    allowed = crit * math.hypot(0.03, 0.03)
    assert check({name: est(6.2 + 0.99 * allowed, 0.03)}, tol, run_dof=7)[0].passed
    outside = check({name: est(6.2 + 1.01 * allowed, 0.03)}, tol, run_dof=7)[0]
    assert outside.status == "fail" and outside.allowed == pytest.approx(allowed)
    assert (
        outside.message.startswith(f"REGRESSION {name}") and "family-wise over 4 entries" in outside.message
    )
    precise = check({name: est(6.2 + 0.9 * allowed, 0.003)}, tol, run_dof=7)[0]
    assert precise.status == "fail"  # more photons in the run: a tighter bound


def test_bonferroni_counts_the_checked_entries_only() -> None:
    """Informational entries never fail, so the family-wise bound is over the checked ones: with two of
    the four entries informational, t* is the quantile for 2 entries (it was for 4)."""
    tol = reference()
    for name in ("k[b=0.4611]", "c_eff_over_c[b=0.4611]"):
        tol[name] = dataclasses.replace(tol[name], informational="a reason")
    name = "s0[b=0.4611]"
    allowed = critical_value(2, 14.0) * math.hypot(0.03, 0.03)
    assert allowed < critical_value(4, 14.0) * math.hypot(0.03, 0.03)
    outside = check({name: est(6.2 + 1.01 * allowed, 0.03)}, tol, run_dof=7)[0]
    assert outside.status == "fail" and "family-wise over 2 entries" in outside.message
    assert check({name: est(6.2 + 0.99 * allowed, 0.03)}, tol, run_dof=7)[0].passed


def test_false_alarm_rate_of_the_rule_is_at_most_alpha() -> None:
    """50 entries, both runs with 8 normal batches of the same mean: the share of runs with any failure
    must be at most 5 % (Bonferroni is conservative). 400 simulated runs; bound 0.05 + 3 binomial sd.
    Control: the reference shifted by 4 combined standard errors fails in (nearly) every run."""
    rng = np.random.default_rng(12)
    n_entries, runs, batches = 50, 400, 8
    shift = 4 * math.sqrt(2 / batches)
    alarms, caught = 0, 0
    for run_index in range(runs):
        run = rng.normal(0.0, 1.0, (n_entries, batches))
        ref = rng.normal(0.0, 1.0, (n_entries, batches))
        names = [f"q{i}[b=1]" for i in range(n_entries)]
        measured = {
            n: est(100 + r.mean(), r.std(ddof=1) / math.sqrt(batches))
            for n, r in zip(names, run, strict=True)
        }
        se_ref = ref.std(axis=1, ddof=1) / math.sqrt(batches)
        tol = {
            n: ReferenceEntry(n, 100 + r.mean(), se, 7, source=SRC)
            for n, r, se in zip(names, ref, se_ref, strict=True)
        }
        alarms += not all_passed(check(measured, tol, run_dof=7))
        if run_index < 50:
            moved = {
                n: ReferenceEntry(n, t.reference + shift, t.stderr, 7, source=SRC) for n, t in tol.items()
            }
            caught += not all_passed(check(measured, moved, run_dof=7))
    rate = alarms / runs
    assert rate <= 0.05 + 3 * math.sqrt(0.05 * 0.95 / runs), rate
    assert caught >= 48, caught


def test_unresolved_fails_and_informational_never_does() -> None:
    name = "s0[b=0.4611]"
    wide = est(6.2, 0.4)  # half-width 0.95 > 10 % of 6.2
    r = check({name: wide}, reference(), run_dof=7, photons=10**6)
    assert r[0].status == "unresolved" and "UNRESOLVED s0[b=0.4611] at 1e+06 photons" in r[0].message
    assert check({name: Estimate(6.2)}, reference(), run_dof=7)[0].status == "unresolved"  # no interval
    info = {
        name: ReferenceEntry(name, 6.2, 0.03, 7, source=SRC, informational="slab estimator, noisy at 1e7")
    }
    r = check({name: wide}, info, run_dof=7)[0]
    assert r.status == "informational" and r.passed and "slab estimator" in r.message
    moved = check({name: est(9.0, 0.03)}, info, run_dof=7)[0]  # resolved and far off: still only reported
    assert moved.status == "informational" and "(fail)" in moved.message and moved.score > 10


def test_nan_missing_and_unreferenced_fail_naming_the_quantity() -> None:
    tol = reference()
    measured = {n: est(t.reference, t.stderr) for n, t in tol.items()}
    measured["s0[b=0.4611]"] = Estimate.failed("fit range is empty")
    del measured["k[b=0.4611]"]
    measured["k[b=0.2]"] = est(0.7, 0.01)
    results = {r.name: r for r in check(measured, tol, run_dof=7)}
    assert results["s0[b=0.4611]"].status == "nan" and "fit range is empty" in results["s0[b=0.4611]"].message
    assert results["k[b=0.4611]"].status == "missing"
    assert results["k[b=0.2]"].status == "unreferenced" and "k[b=0.2]" in results["k[b=0.2]"].message
    assert not all_passed(list(results.values()))
    assert summarize(list(results.values())).count("\n") == 3


def test_informational_nan_reference_round_trips_and_never_fails(tmp_path: Path) -> None:
    name = "s0_slice[b=0.05]"
    tol = {
        name: ReferenceEntry(
            name, math.nan, math.nan, 7, source=SRC, informational="NaN in the reference run"
        )
    }
    path = tmp_path / "t.toml"
    write_reference_file(path, tol)
    loaded = load_reference_file(path)[name]
    assert math.isnan(loaded.reference) and loaded.informational == "NaN in the reference run"
    for value in (Estimate.failed("empty"), est(6.0, 0.1)):
        assert check({name: value}, tol, run_dof=7)[0].status == "informational"


def test_write_load_round_trip(tmp_path: Path) -> None:
    tol = reference()
    path = tmp_path / "reference.toml"
    write_reference_file(path, tol)
    text = path.read_text()
    assert "[source]" in text and 'run_id = "20261215-ref"' in text and "format = 2" in text
    assert load_reference_file(path) == tol
    measured = {n: est(t.reference, t.stderr) for n, t in tol.items()}
    assert [r.status for r in check(measured, path, run_dof=7)] == ["pass"] * 4


def test_per_quantity_sources_round_trip(tmp_path: Path) -> None:
    other = Source("2025-02-01-thin", 10**8, "2025-02-01", "0.1.0+g000000000000", note="cuda backend")
    tol = reference()
    tol["s0[b=0.4611]"] = ReferenceEntry("s0[b=0.4611]", 6.2, 0.02, 15, source=other)
    path = tmp_path / "t.toml"
    write_reference_file(path, tol)
    loaded = load_reference_file(path)
    assert loaded == tol and loaded["s0[b=0.4611]"].source.note == "cuda backend"


HEADER = '[source]\nrun_id = "r"\nphotons = 1\ndate = "d"\ncode_version = "v"\n'


@pytest.mark.parametrize(
    ("body", "needle"),
    [
        ('[quantities."s0"]\nstderr = 0.5\ndof = 7\n', "no 'reference'"),
        ('[quantities."s0"]\nreference = 8.0\ndof = 7\n', "no 'stderr'"),
        ('[quantities."s0"]\nreference = 8.0\nstderr = -1.0\ndof = 7\n', "negative"),
        ('[quantities."s0"]\nreference = 8.0\nstderr = 0.1\ndof = 0\n', "dof = 0.0"),
        ('[quantities."s0"]\nreference = nan\nstderr = 0.1\ndof = 7\n', "needs 'informational'"),
        ('[quantities."s0"]\nreference = 8.0\nstderr = 0.1\ndof = 7\ntol = 3\n', "unknown keys"),
        ('[quantities."s0"]\nreference = 8.0\nstderr = 0.1\ndof = 7\nresolves_at = "many"\n', "photon count"),
        ('[quantities."s0"]\nreference = 8.0\nstderr = 0.1\ndof = 7\nresolves_at = -5\n', "resolves_at = -5"),
        (
            '[source.extra]\nx = 1\n[quantities."s0"]\nreference = 8.0\nstderr = 0.1\ndof = 7\n',
            "unknown keys",
        ),
    ],
)
def test_bad_files_raise_naming_the_problem(tmp_path: Path, body: str, needle: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("format = 2\n" + HEADER + body)
    with pytest.raises(ValueError, match=needle):
        load_reference_file(path)


def test_old_format_is_refused_with_the_way_out(tmp_path: Path) -> None:
    path = tmp_path / "old.toml"
    path.write_text("format = 1\n" + HEADER + '[quantities."s0"]\nreference = 8.0\nabs_tol = 0.5\n')
    with pytest.raises(ValueError, match=r"format = 1 is not supported.*--update-reference"):
        load_reference_file(path)


def test_missing_source_raises(tmp_path: Path) -> None:
    path = tmp_path / "nosource.toml"
    path.write_text('format = 2\n[quantities."s0"]\nreference = 8.0\nstderr = 0.5\ndof = 7\n')
    with pytest.raises(ValueError, match="no source"):
        load_reference_file(path)


def test_tolerances_from_measured_marks_what_the_quick_run_cannot_resolve() -> None:
    """At 3e7 reference photons, checked at 1e7: a predicted half-width t se sqrt(3) beyond 10 % / 1.7 of
    the value is informational; NaN and interval-less entries are kept, informational, with the reason."""
    measured = {
        "s0[b=0.4611]": est(6.2, 0.03),  # predicted 0.12 < 0.36: checked
        "k[b=0.1]": est(0.4, 0.01),  # predicted 0.041 > 0.0235: informational
        "k[b=0.05]": Estimate.failed("fit range is empty"),
        "fwhm[b=0.05,x=60]": Estimate(3.0, reason="3 of 8 jackknife replicates are NaN: no interval"),
    }
    tol = reference_entries_from_measured(measured, source=SRC, dof=7, check_photons=10**7)
    assert list(tol) == list(measured)
    assert tol["s0[b=0.4611]"].checked and tol["s0[b=0.4611]"].stderr == 0.03
    assert "may be unresolved at 1e+07 photons" in tol["k[b=0.1]"].informational
    assert tol["k[b=0.05]"].informational == "NaN in the reference run: fit range is empty"
    assert "no interval in the reference run" in tol["fwhm[b=0.05,x=60]"].informational
    assert all_passed(check(measured, tol, run_dof=7))


def test_quantity_names() -> None:
    assert quantity_name("s0", b=0.4611) == "s0[b=0.4611]"
    assert quantity_name("fwhm", b=0.1, x=50) == "fwhm[b=0.1,x=50]"
    with pytest.raises(ValueError, match="name"):
        quantity_name("s0[b]")


def test_calibration_runs_mark_only_what_they_do_not_resolve() -> None:
    """Ten calibration runs at the check's photon count: an entry with an unresolved run is
    informational with the photons that resolve it; one whose runs scatter beyond their errors and one
    whose runs sit off the reference stay checked, and :func:`calibration_warnings` names each with its
    cause; an honest entry is neither."""
    rng = np.random.default_rng(5)
    names = ["honest[b=1]", "overdispersed[b=1]", "offset[b=1]", "wide[b=1]"]
    reference = {n: est(10.0, 0.05) for n in names}
    runs = []
    for _ in range(10):
        run = {n: est(10.0 + rng.normal(0, 0.1), 0.1) for n in names}
        run["overdispersed[b=1]"] = est(10.0 + rng.normal(0, 0.4), 0.1)
        run["offset[b=1]"] = est(11.0 + rng.normal(0, 0.1), 0.1)
        runs.append(run)
    runs[3]["wide[b=1]"] = est(10.0, 0.5)  # half-width 1.2 > 10 % of 10 / 1.2
    tol = reference_entries_from_measured(reference, source=SRC, dof=7, check_photons=10**7, calibration=runs)
    assert [n for n in names if tol[n].checked] == names[:3]
    assert "unresolved" in tol["wide[b=1]"].informational and tol["wide[b=1]"].resolves_at > 10**7
    warnings = calibration_warnings(tol, runs, dof=7)
    assert len(warnings) == 2
    assert warnings[0].startswith("overdispersed[b=1]: its standard errors understate the scatter")
    assert warnings[1].startswith("offset[b=1]: its value depends on the photon count")
    with pytest.raises(ValueError, match="calibration has 1 run"):
        reference_entries_from_measured(reference, source=SRC, dof=7, calibration=runs[:1])


def test_an_unresolved_entry_is_checked_from_the_photons_that_resolve_it(tmp_path: Path) -> None:
    """The predicted half-width of ``k[b=0.1]`` at 1e7 photons is 0.041 against 0.0235 (10 % / 1.7):
    informational there, with the count that resolves it, t se sqrt(3e7 / N) = 0.0235 at N = 3.1e7
    (predicted 0.0408 x 1.7 / 0.04 squared times 1e7, rounded up). A run at that count is checked: a
    value 20 standard errors off fails it; at 1e7 photons the same value is informational. The count
    survives the file's round trip, and the Bonferroni critical value counts the entry only where it is
    checked."""
    measured = {"s0[b=0.4611]": est(6.2, 0.03), "k[b=0.1]": est(0.4, 0.01)}
    tol = reference_entries_from_measured(measured, source=SRC, dof=7, check_photons=10**7)
    entry = tol["k[b=0.1]"]
    predicted = T7 * 0.01 * math.sqrt(3)
    expected = 10**7 * (predicted * 1.7 / 0.04) ** 2
    assert expected <= entry.resolves_at < expected * 1.1  # rounded up to two digits
    assert f"checked from {entry.resolves_at:.2g} photons" in entry.informational
    path = tmp_path / "ref.toml"
    write_reference_file(path, tol)
    assert load_reference_file(path)["k[b=0.1]"].resolves_at == entry.resolves_at
    off = {"s0[b=0.4611]": est(6.2, 0.03), "k[b=0.1]": est(0.4 + 20 * 0.01, 0.01)}
    low, high = (
        {r.name: r for r in check(off, tol, run_dof=7, photons=photons)}
        for photons in (10**7, entry.resolves_at)
    )
    assert low["k[b=0.1]"].status == "informational" and high["k[b=0.1]"].status == "fail"
    assert high["s0[b=0.4611]"].critical == pytest.approx(critical_value(2, 14.0), rel=0.05)
    assert low["s0[b=0.4611]"].critical < high["s0[b=0.4611]"].critical


def test_a_failed_calibration_run_silences_nothing() -> None:
    """One of ten calibration runs 50 standard errors off: the entry stays checked, and
    :func:`calibration_failures` lists that run (the file's false alarm)."""
    reference = {"k[b=1]": est(10.0, 0.05)}
    runs = [{"k[b=1]": est(10.0, 0.1)} for _ in range(10)]
    runs[4] = {"k[b=1]": est(15.0, 0.1)}
    tol = reference_entries_from_measured(reference, source=SRC, dof=7, check_photons=10**7, calibration=runs)
    assert tol["k[b=1]"].checked
    failures = calibration_failures(tol, runs, run_dof=7, photons=10**7)
    assert [bool(f) for f in failures] == [i == 4 for i in range(10)]
    assert failures[4][0].startswith("k[b=1] (+")
