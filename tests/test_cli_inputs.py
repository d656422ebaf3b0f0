"""Bad input to every subcommand: one line naming the option or path, exit status 2, no traceback, and
no work done (the functions that would do the work are replaced by ones that fail the test).

Unwritable paths lie under a regular file (``/etc/passwd/x``: no folder can be created there, not even
by root, for whom permission bits do not count) or in ``/proc``. Numbers refer to issue 14's items.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

import mspsf.cli
import mspsf.mc
import mspsf.mc.mitsuba_export
import mspsf.render.renderer
import mspsf.runs.reference_update
import mspsf.runs.render_comparison
import mspsf.runs.sweep
import mspsf.runs.validate_job
from mspsf.cli import main
from mspsf.validate import Estimate, ReferenceEntry, Source, check
from mspsf.validate.reference_making import write_reference_file

UNWRITABLE = "/etc/passwd/x"
MISSING = "/nonexistent/input"
SWEEP = textwrap.dedent(
    """
    name = "t"
    batches = 2
    distances = [10.0]
    [fixed]
    length = 20.0
    photons = 1000
    [grid]
    b = [0.3]
    g = [0.9]
    """
)


@pytest.fixture(autouse=True)
def no_work(monkeypatch, tmp_path):
    """Any simulation, render or sweep fails the test; the current folder is a temporary one."""

    def fail(*args, **kwargs):
        pytest.fail("work started before the input was checked")

    for module, name in (
        (mspsf.mc, "simulate"),
        (mspsf.runs.validate_job, "simulate_all"),
        (mspsf.runs.sweep, "run_sweep"),
        (mspsf.render.renderer, "render"),
        (mspsf.runs.render_comparison, "run_render_comparison"),
        (mspsf.mc.mitsuba_export, "write_scene_xml"),
    ):
        monkeypatch.setattr(module, name, fail)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MSPSF_STORE", raising=False)


def _refused(capsys, argv: list[str], *expected: str) -> str:
    """Run ``mspsf argv``; assert exit 2 and one stderr line holding every ``expected`` text."""
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2, err
    assert "Traceback" not in err
    assert err.count("\n") == 1 and err.startswith("mspsf: error: "), err
    for text in expected:
        assert text in err, err
    return err


def _sweep_file(tmp_path: Path) -> str:
    path = tmp_path / "t.toml"
    path.write_text(SWEEP)
    return str(path)


# -- every subcommand: an unwritable output path and a missing input file (item 4) ------------------
MC = ["mc", "-b", "0.2", "-n", "100", "-q"]
EXPORT = ["export-scene", "-b", "0.2"]
VALIDATE = ["validate", "-q", "-b", "0.2"]


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        ([*MC, "-o", f"{UNWRITABLE}/tank.nc"], "--out"),
        ([*EXPORT, "-o", f"{UNWRITABLE}/tank.xml"], "--out"),
        ([*VALIDATE, "--reports", UNWRITABLE], "--reports"),
        ([*VALIDATE, "--store", UNWRITABLE], "--store"),
        ([*VALIDATE, "--store", "/proc/x"], "--store"),
        (["sweep", "SWEEP", "-q", "--reports", UNWRITABLE], "--reports"),
        (["sweep", "SWEEP", "-q", "--store", UNWRITABLE], "--store"),
        (["render", "room", "--out", UNWRITABLE], "--out"),
        (["render-report", "--out", UNWRITABLE], "--out"),
    ],
)
def test_unwritable_output_is_refused_before_work(capsys, tmp_path, argv, option):
    argv = [_sweep_file(tmp_path) if a == "SWEEP" else a for a in argv]
    _refused(capsys, argv, option, UNWRITABLE if "/proc" not in " ".join(argv) else "/proc/x")


@pytest.mark.parametrize(
    "argv",
    [
        ["validate", "-q", "-b", "0.2"],
        ["sweep", "SWEEP", "-q"],
        ["render", "room", "--compare", "--out", "out"],
        ["render-report", "--out", "out"],
    ],
)
def test_unwritable_store_from_the_environment_is_refused(capsys, tmp_path, monkeypatch, argv):
    monkeypatch.setenv("MSPSF_STORE", UNWRITABLE)
    argv = [_sweep_file(tmp_path) if a == "SWEEP" else a for a in argv]
    _refused(capsys, argv, "MSPSF_STORE", UNWRITABLE)


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        ([*MC, "--density", MISSING], "--density"),
        ([*EXPORT, "--density", MISSING], "--density"),
        ([*VALIDATE, "--reference", MISSING], "--reference"),
        (["sweep", MISSING], "sweep file"),
    ],
)
def test_missing_input_file_is_refused_before_work(capsys, argv, option):
    _refused(capsys, argv, option, MISSING)


def test_model_has_no_files_and_refuses_bad_values(capsys):
    """`model` reads and writes no file; its bad values are refused like the others'."""
    _refused(capsys, ["model", "-b", "0.2", "-S", "-5"], "S = -5.0")


# -- item 2: a typo in --reference, a malformed file ------------------------------------------------
def test_malformed_reference_file_is_named(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[quantities\n")
    _refused(capsys, [*VALIDATE, "--reference", str(bad)], "--reference", str(bad), "Expected")
    # the option's old name still reads the file
    _refused(capsys, [*VALIDATE, "--tolerances", str(bad)], "--reference", str(bad), "Expected")
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    _refused(capsys, [*VALIDATE, "--reference", str(folder)], "is not a file")


# -- item 4: density files, sizes, the scheduler --------------------------------------------------------
def test_density_folder_and_text_file_are_refused(capsys, tmp_path):
    _refused(capsys, [*MC, "--density", str(tmp_path)], "--density", "is not a file")
    text = tmp_path / "rho.npy"
    text.write_text("not an array\n")
    _refused(capsys, [*MC, "--density", str(text)], "--density", "is not a .npy array file")


def test_huge_tank_and_render_grid_are_refused(capsys):
    _refused(capsys, [*MC, "--length", "1e9"], "tank length = 1000000000.0 mm", "bins")
    _refused(capsys, ["render", "room", "--grid", "3000"], "--grid = 3000", "2 to 512")


def test_unreachable_scheduler_is_refused_at_once(capsys, tmp_path):
    _refused(
        capsys, ["sweep", _sweep_file(tmp_path), "-q", "--scheduler", "tcp://127.0.0.1:1"], "--scheduler"
    )
    _refused(capsys, ["sweep", _sweep_file(tmp_path), "-q", "--scheduler", "nonsense"], "--scheduler")


# -- item 7: values accepted without complaint before ------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        ([*MC, "--max-angle", "-5"], "--max-angle = -5.0"),
        ([*VALIDATE, "--max-angle", "-5"], "--max-angle = -5.0"),
        ([*EXPORT, "--spp", "-3"], "--spp = -3"),
        ([*EXPORT, "--resolution", "0"], "--resolution = 0"),
        (["render", "room", "--height", "0"], "--height = 0"),
        (["render", "room", "--grid", "0"], "--grid = 0"),
        (["render", "room", "--grid", "1"], "--grid = 1"),
        (["model", "--isotropic", "--g", "0.5"], "--g = 0.5 has no effect with --isotropic"),
        ([*MC, "-n", "1e30"], "--photons = 1e+30"),
        ([*MC, "--isotropic", "--g", "0.5"], "--g = 0.5"),
    ],
)
def test_absurd_values_are_refused(capsys, argv, expected):
    _refused(capsys, argv, expected)


def test_update_reference_from_few_photons_warns_before_work(capsys, tmp_path, monkeypatch):
    class Started(Exception):
        pass

    def started(*args, **kwargs):
        raise Started

    monkeypatch.setattr(mspsf.runs.validate_job, "simulate_all", started)
    with pytest.raises(Started):
        main([*VALIDATE, "-n", "1e5", "--update-reference", "--reference", str(tmp_path / "t.toml")])
    err = capsys.readouterr().err
    assert "warning: --update-reference from 1.0e+05 photons per b, fewer than the reference's 3e+07" in err


def test_the_update_checks_every_input_before_it_announces_its_target(capsys, tmp_path):
    """A bad --workers or --reports is refused before --update-reference says what it will rewrite (or
    creates the target's folder)."""
    target = tmp_path / "new" / "t.toml"
    update = [*VALIDATE, "--update-reference", "--reference", str(target)]
    _refused(capsys, [*update, "--workers", "0"], "--workers = 0")
    _refused(capsys, [*update, "--reports", f"{UNWRITABLE}/r"], "--reports")
    assert not target.parent.exists()


def test_the_check_job_does_not_take_the_update():
    args = mspsf.cli.build_parser().parse_args(["validate", "--update-reference"])
    with pytest.raises(ValueError, match="--update-reference is its own job"):
        mspsf.runs.validate_job.main_validate(args)


def test_update_reference_needs_a_path_where_the_package_is_not_writable(capsys, monkeypatch):
    monkeypatch.setattr(mspsf.runs.reference_update, "REFERENCE_FILE", Path("/proc/x/reference.toml"))
    _refused(capsys, [*VALIDATE, "--update-reference"], "is not writable", "give --reference PATH")
    _refused(capsys, [*VALIDATE, "--update-reference", "--reference", f"{UNWRITABLE}/t.toml"], "--reference")


# -- item 8: errors that name the parameter ------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["validate", "-n", "nan"], "--photons = nan"),
        (["validate", "--reference-photons", "-1"], "--reference-photons = -1.0"),
        (["validate", "--seed", "-3"], "--seed = -3"),
        (["validate", "--batches", "2"], "--batches = 2"),
        (["validate", "--calibration-runs", "3"], "--calibration-runs goes with --update-reference"),
        (["validate", "--calibration-runs", "20"], "--calibration-runs goes with --update-reference"),
        (["validate", "--update-reference", "--calibration-runs", "1"], "--calibration-runs = 1"),
        (["validate", "-b", "0.2", "-1"], "--scatterings"),
        (["render-report", "--scenes", ""], "--scenes = ''"),
        (["render-report", "--scenes", "room,nope"], "--scenes = 'room,nope'"),
        (["mc", "-b", "0.2", "--seed", "-3"], "--seed = -3"),
    ],
)
def test_errors_name_the_parameter(capsys, argv, expected):
    _refused(capsys, argv, expected)


# -- item 10: b values without references; invalid sweep points ------------------------------------------
def test_b_without_any_reference_is_refused_before_work(capsys):
    _refused(
        capsys,
        ["validate", "-b", "0.3"],
        "--scatterings 0.3",
        "no reference values for b = 0.3",
        "--no-check",
    )
    _refused(capsys, ["validate", "--no-check", "--reference", "x.toml"], "--no-check")


def test_a_b_without_references_among_others_is_refused_before_work(tmp_path, capsys):
    """A file with references for b = 0.2 and 0.3, a run of b = 0.2 and 0.5: refused before work (the
    b = 0.5 quantities could not be checked), naming b = 0.5; a run of b = 0.2 alone checks only its own
    entries (the b = 0.3 ones are not MISSING)."""
    source = Source("r", 10**7, "2026-01-01", "0")
    tolerances = {
        name: ReferenceEntry(name, 1.0, 0.01, 7, source=source)
        for name in ("k_slice[b=0.2]", "k_slice[b=0.3]")
    }
    path = tmp_path / "t.toml"
    write_reference_file(path, tolerances)
    _refused(
        capsys, ["validate", "-b", "0.2", "0.5", "--reference", str(path)], "no reference values for b = 0.5"
    )
    args = mspsf.cli.build_parser().parse_args(["validate", "-b", "0.2", "--reference", str(path)])
    config = mspsf.runs.validate_job.config_from_args(args)
    name, chosen = mspsf.runs.validate_job._load_references(args, config)
    assert name == str(path) and list(chosen) == ["k_slice[b=0.2]"]
    results = check({"k_slice[b=0.2]": Estimate(1.0, 0.98, 1.02, stderr=0.01)}, chosen, run_dof=7)
    assert [r.status for r in results] == ["pass"]


def test_sweep_with_an_invalid_point_is_refused_before_work(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(SWEEP.replace("g = [0.9]", "g = [0.9, 1.0]"))
    _refused(capsys, ["sweep", str(path), "-q"], "1 invalid points", "g = 1.0")
    assert not (tmp_path / "reports").exists()


# -- items 9 and 11: misleading output, file names -----------------------------------------------------
def test_unresolved_rmse_is_not_printed_as_zero():
    from mspsf.render.compare import image_metrics, rmse_text

    reference = np.full((4, 4), 1.0)
    noisy = image_metrics(np.zeros((4, 4)), reference, stderr=np.full((4, 4), 2.0))
    assert math.isnan(noisy["rel_rmse"]) and not noisy["rel_rmse_resolved"]
    assert noisy["rel_rmse_bound"] == pytest.approx(2.0)
    assert rmse_text(noisy) == "unresolved (< 2.000, the reference noise)"
    clear = image_metrics(np.zeros((4, 4)), reference, stderr=np.full((4, 4), 0.1))
    assert clear["rel_rmse_resolved"] and rmse_text(clear) == f"{math.sqrt(1 - 0.01):.3f}"


def test_missed_fraction_names_its_interval():
    import xarray as xr

    from mspsf.validate import width_quantities

    table = xr.Dataset(
        {
            "missed_fraction": ("distance", [0.2]),
            "missed_fraction_low": ("distance", [0.1]),
            "missed_fraction_high": ("distance", [0.3]),
            "missed_fraction_stderr": ("distance", [0.05]),
            "missed_fraction_reason": ("distance", [""]),
        },
        coords={"distance": [60.0]},
        attrs={"confidence_level": 0.95, "interval_method": "jackknife-t"},
    )
    (estimate,) = width_quantities(
        table, scattering=0.2, statistic="missed_fraction", name="missed_fraction"
    ).values()
    tolerance = ReferenceEntry("missed_fraction[b=0.2,x=60]", 0.9, 0.01, 7, source=Source("r", 1, "d", "v"))
    (result,) = check({"missed_fraction[b=0.2,x=60]": estimate}, {tolerance.name: tolerance}, run_dof=7)
    assert "(95% jackknife-t)" in result.message and "nan%" not in result.message


def test_truncation_warning_names_the_flag(tmp_path, monkeypatch):
    from mspsf.mc import TruncationWarning

    monkeypatch.undo()  # this test simulates
    monkeypatch.chdir(tmp_path)
    argv = ["mc", "-b", "1", "-n", "200", "-q", "--length", "20", "--width", "20", "--height", "20"]
    with pytest.warns(TruncationWarning, match="mspsf mc --max-events"):
        assert main([*argv, "--max-events", "2", "-o", "t.nc"]) == 0


def test_default_mc_names_differ_by_engine_phase_and_density():
    from mspsf.cli import _default_mc_name, build_parser

    def name(*extra):
        return _default_mc_name(build_parser().parse_args(["mc", "-b", "0.2", *extra]))

    names = {
        name(),
        name("--engine", "mitsuba"),
        name("--g", "0.5"),
        name("--density", "a.npy"),
        name("-n", "1e5"),
    }
    assert len(names) == 5
    assert name() == name() and name().startswith("mc_custom_b0.2_g0.9_seed0_")


# -- item 12 ------------------------------------------------------------------------------------------
def test_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0 and capsys.readouterr().out.startswith("mspsf 0.1.0")


# -- item 13 ------------------------------------------------------------------------------------------
def test_no_file_of_the_project_cites_a_file_outside_it():
    root = Path(__file__).resolve().parents[1]
    files = [
        p
        for folder in ("mspsf", "tests", "docs")
        for p in (root / folder).rglob("*")
        if p.suffix in (".py", ".md")
    ]
    files += [root / "README.md"]
    citing = [str(p.relative_to(root)) for p in files if p != Path(__file__) and "PAPER.md" in p.read_text()]
    assert citing == []
