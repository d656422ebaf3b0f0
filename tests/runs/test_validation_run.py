"""The validation run end to end on a tiny configuration: report, caching, regression check."""

import json
import math

import pytest
import xarray as xr

import mspsf.mc
from mspsf.cli import build_parser
from mspsf.reports.figures import ALL_FIGURES
from mspsf.runs.reference_update import main_update_reference
from mspsf.runs.validate_job import main_validate
from mspsf.runs.validation import ValidationConfig
from mspsf.validate import load_reference_file
from mspsf.validate.reference_making import write_reference_file


def _args(tmp_path, *extra, quiet=True):
    return build_parser().parse_args(
        [
            "validate",
            *(["-q"] if quiet else []),
            "-n",
            "20000",
            "--batches",
            "3",
            "--reference-photons",
            "9000",
            "--side-view-photons",
            "200000",
            "--volpath-spp",
            "512",
            "-b",
            "0.01",
            "0.2",
            "--store",
            str(tmp_path / "store"),
            "--reports",
            str(tmp_path / "reports"),
            "--reference",
            str(tmp_path / "reference.toml"),
            *extra,
        ]
    )


@pytest.fixture(scope="module")
def reference_run(tmp_path_factory):
    """One tiny run that writes its own reference tolerances (b = 0.01: c_eff's fit range starts at
    3 / c = 291 mm, beyond the 184 mm tank), its b values analysed on two worker processes."""
    tmp_path = tmp_path_factory.mktemp("validate")
    status = main_update_reference(
        _args(tmp_path, "--update-reference", "--calibration-runs", "2", "--workers", "2")
    )
    return tmp_path, status


def test_report_has_every_figure_and_the_summary(reference_run):
    tmp_path, status = reference_run
    assert status == 0
    (run_dir,) = (tmp_path / "reports").iterdir()
    html = (run_dir / "index.html").read_text()
    for name in ALL_FIGURES:
        assert (run_dir / f"{name}.png").stat().st_size > 1000
        assert f"alt='{name}'" in html
    summary = json.loads((run_dir / "summary.json").read_text())
    assert "s0_slice[b=0.2]" in summary["quantities"]
    assert "c_eff_over_c[b=0.2]" in summary["quantities"]
    radial = summary["quantities"]["rms_radius_radial_slice[b=0.2,x=120]"]
    assert radial["method"] == "jackknife-t" and radial["low"] < radial["value"] < radial["high"]
    verdicts = {row["verdict"].split(":")[0] for row in summary["claims"]}
    assert verdicts <= {"consistent", "inconsistent", "unresolved"} and "inconsistent" in verdicts
    decades = [row for row in summary["claims"] if "decade" in row["definition"]]
    assert len(decades) == 3 and all(0 < row["measured"] < 1 for row in decades)
    titles = {s["title"] for s in summary["sections"]}
    assert summary["sections"][0]["title"] == "The paper's claims judged"
    assert {"Widths of the radial estimators (the default)", "The first order in or out"} <= titles
    missed = summary["quantities"]["missed_fraction[b=0.2,x=60]"]  # its interval is named: no "(nan% )"
    assert missed["level"] == 0.95 and missed["method"] == "jackknife-t"
    thin = summary["quantities"]["c_eff[b=0.01]"]  # NaN with its reason, not an error (issue 14, item 3)
    assert math.isnan(thin["value"]) and "fit range 291.3 to 174 mm is empty" in thin["reason"]
    (agreement,) = [s for s in summary["sections"] if s["title"].startswith("The two Monte Carlo references")]
    tallies = {row["tally"] for row in agreement["rows"]}
    assert {"fluence_scattered", "slice", "escape"} < tallies
    assert any("volpath" in tally for tally in tallies)
    engines = [row for row in agreement["rows"] if "volpath" not in row["tally"]]
    assert all(row["agree"] for row in engines), engines


def test_figures_redraw_from_the_stored_analysis(reference_run):
    tmp_path, _ = reference_run
    (run_dir,) = (tmp_path / "reports").iterdir()
    with xr.open_dataset(run_dir / "analysis.nc", engine="h5netcdf") as analysis:
        for draw in ALL_FIGURES.values():
            assert draw(analysis.load()) is not None


def test_rerun_uses_the_store_and_passes_its_reference(reference_run, monkeypatch, capsys):
    tmp_path, _ = reference_run

    def fail(*args, **kwargs):
        raise AssertionError("a cached batch was simulated again")

    monkeypatch.setattr(mspsf.mc, "simulate", fail)
    (first,) = (tmp_path / "reports").iterdir()
    assert main_validate(_args(tmp_path, "--workers", "1", quiet=False)) == 0
    err = capsys.readouterr().err  # a bar per stage after the Monte Carlo (issue 14, item 6)
    for stage in ("Monte Carlo batches", "fits and engine cross-check per b", "volpath", "figures"):
        assert stage in err, err
    (again,) = set((tmp_path / "reports").iterdir()) - {first}
    quantities = [json.loads((run / "summary.json").read_text())["quantities"] for run in (first, again)]
    assert json.dumps(quantities[0], sort_keys=True) == json.dumps(quantities[1], sort_keys=True)


def test_perturbed_reference_fails_and_names_the_quantity(reference_run, capsys):
    tmp_path, _ = reference_run
    path = tmp_path / "reference.toml"
    tolerances = load_reference_file(path)
    name = next(n for n, t in tolerances.items() if t.checked and "b=0.2" in n)  # resolved: compared
    t = tolerances[name]
    moved = t.reference + 30 * math.hypot(t.stderr, t.stderr)  # beyond any t* of a 3-batch run
    tolerances[name] = type(t)(name, moved, t.stderr, t.dof, source=t.source)
    perturbed = tmp_path / "perturbed.toml"
    write_reference_file(perturbed, tolerances)
    args = _args(tmp_path)
    args.reference = str(perturbed)
    assert main_validate(args) == 1
    assert name in capsys.readouterr().err


def test_distance_outside_the_tank_is_rejected_before_running():
    with pytest.raises(ValueError, match="outside the tank"):
        ValidationConfig(check_distances=(60.0, 300.0))


def test_sensitivity_rows_say_why_a_fit_means_little():
    """The b = 0.1, 2-degree row of the quick default (issue 14, item 12: s0 = -10.0, k = 2.7e-05 with no
    reason): 15 of 100 bootstrap replicates failed, and k's covariance interval reaches 0."""
    from mspsf.runs.validation import _fit_reason
    from mspsf.validate import Estimate
    from mspsf.validate.shift_factor import ShiftFactorFit

    def fit(k, k_boot, correlation):
        return ShiftFactorFit(
            Estimate(-10.04, -67.0, 47.0, level=0.95, method="covariance"),
            k,
            0.1,
            (100.0, 174.0),
            "",
            correlation=correlation,
            s0_interval=Estimate(-10.04, reason=k_boot.reason) if k_boot.reason else k_boot,
            k_interval=k_boot,
        )

    failed = Estimate(2.7e-5, reason="only 85 of 100 bootstrap replicates gave a finite value")
    degenerate = fit(Estimate(2.7e-5, -1.9e-4, 2.5e-4, level=0.95, method="covariance"), failed, 0.9996)
    reason = _fit_reason(degenerate)
    assert reason.startswith("only 85 of 100 bootstrap replicates") and "reaches 0" in reason
    sound = fit(Estimate(0.42, -0.06, 0.9, level=0.95), Estimate(0.42, 0.25, 0.68, level=0.95), 0.9)
    assert _fit_reason(sound) == ""  # the bootstrap interval, which the report shows, excludes 0
