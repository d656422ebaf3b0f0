"""What a new user tripped on (issue 26): jobs that start without a word, messages that mislead.

Each test fails on the behaviour the trial found (named in its docstring). Work that must not start is
replaced by a function that fails the test; work that may start raises :class:`Started`.
"""

from __future__ import annotations

import math
import shlex
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import mspsf.mc
import mspsf.render.scenes
import mspsf.runs.render_comparison
import mspsf.runs.sweep
import mspsf.runs.validate_job
import mspsf.runs.validation
from mspsf import job_budget
from mspsf.cli import build_parser, main
from mspsf.runs.validation import QUICK_PHOTONS, REFERENCE_FILE, ValidationConfig, job_estimate
from mspsf.scene import HenyeyGreenstein, Medium, Tank
from mspsf.store import Store
from mspsf.validate import CheckResult, Estimate, load_reference_file
from mspsf.validate.reference_file import predicted_unresolved


class Started(Exception):
    """Raised by a stand-in for the work: the job got past its checks."""


def _start(*args, **kwargs):
    raise Started


@pytest.fixture(autouse=True)
def work_is_watched(monkeypatch, tmp_path):
    """The Monte Carlo, the validation's batches, the sweep and a render's scene raise :class:`Started`."""
    for module, name in (
        (mspsf.mc, "simulate"),
        (mspsf.render.scenes, "build_scene"),
        (mspsf.runs.validate_job, "simulate_all"),
        (mspsf.runs.sweep, "run_sweep"),
    ):
        monkeypatch.setattr(module, name, _start)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("MSPSF_STORE", raising=False)


def _refused(capsys, argv: list[str], *expected: str) -> str:
    """``mspsf argv`` exits 2 before any work with one line holding every ``expected`` text."""
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1 and err.startswith("mspsf: error: "), err
    for text in expected:
        assert text in err, err
    return err


def _sweep(tmp_path: Path, photons: str) -> str:
    path = tmp_path / "big.toml"
    path.write_text(
        textwrap.dedent(
            f"""
            name = "big"
            batches = 4
            [fixed]
            photons = {photons}
            [grid]
            b = [0.1, 0.2]
            """
        )
    )
    return str(path)


# -- items 1 and 2: estimates before work, refused beyond the limit unless --yes ---------------------
def test_mc_of_1e12_photons_prints_its_estimate_and_stops(capsys):
    """The trial: ``mc -b 0.2 -n 1e12`` started a job of about 8.6 days without a word."""
    err = _refused(capsys, ["mc", "-b", "0.2", "-n", "1e12", "-q"], "estimate: about", "days", "--yes")
    assert "nothing has run" in err


def test_mc_beyond_the_limit_starts_with_yes(capsys):
    with pytest.raises(Started):
        main(["mc", "-b", "0.2", "-n", "1e11", "-q", "--yes"])
    assert "estimate: about" in capsys.readouterr().err


def test_sweep_with_1e13_photons_is_refused(capsys, tmp_path):
    """The trial: ``photons = 1e13`` under ``[fixed]`` was accepted and ran, while ``mc -n 1e13`` was not."""
    err = _refused(capsys, ["sweep", _sweep(tmp_path, "1e13"), "-q"], "every point (2)", "photons", "1e+12")
    assert err.count("is not valid") == 1  # said once, not once per point


def test_sweep_beyond_the_time_limit_prints_its_estimate_and_stops(capsys, tmp_path):
    _refused(capsys, ["sweep", _sweep(tmp_path, "1e11"), "-q"], "estimate: about", "2 points", "--yes")
    with pytest.raises(Started):
        main(["sweep", _sweep(tmp_path, "1e11"), "-q", "--yes"])


def test_validate_beyond_the_time_limit_prints_its_estimate_and_stops(capsys):
    # 22 runs of 8 batches: per b the main run (every filter), the wider tank and the two engines; side views
    _refused(capsys, ["validate", "-q", "-n", "1e12"], "estimate: about", "176 Monte Carlo batches")


def test_the_quick_default_and_its_update_are_within_the_limit(tmp_path):
    """The README's main job must start without ``--yes``; the reference update's estimate names its
    calibration runs (the trial: about an hour with no word of time) and needs ``--yes``. (The estimate
    is the cost model's, the same on every machine: about 2.5 min for the main job.)"""
    store = Store(tmp_path)
    quick = job_estimate(ValidationConfig(), store)
    update = job_estimate(ValidationConfig(photons=3 * 10**7), store, calibration_runs=20)
    assert 30 < quick.seconds < job_budget.TIME_LIMIT_S, quick
    assert update.seconds > job_budget.TIME_LIMIT_S and "20 calibration runs" in update.what


def test_a_cached_batch_is_not_estimated_again(tmp_path):
    """The validation's estimate counts only the batches the store lacks."""
    store = Store(tmp_path)
    config = ValidationConfig(scatterings=(0.2,))
    before = job_estimate(config, store)
    spec = mspsf.runs.validation.main_run_spec(config, 0.2)
    path = store.path("mc", spec.batch_key(0))
    path.parent.mkdir(parents=True)
    path.write_bytes(b"")
    after = job_estimate(config, store)
    assert after.seconds < before.seconds
    assert int(before.what.split()[4]) - int(after.what.split()[4]) == 1, (before.what, after.what)


def test_the_monte_carlo_estimate_grows_with_photons_and_optical_depth():
    def tank(b: float) -> Tank:
        return Tank(Medium(0.0003, b, HenyeyGreenstein(0.9)), length=184.0)

    assert job_budget.mc_seconds(tank(0.2), 2e6) > job_budget.mc_seconds(tank(0.2), 1e6)
    assert job_budget.mc_seconds(tank(0.4), 1e6) > job_budget.mc_seconds(tank(0.2), 1e6)
    assert job_budget.mc_seconds(tank(0.2), 1e6, "mitsuba") > job_budget.mc_seconds(tank(0.2), 1e6)
    with pytest.raises(ValueError, match="engine"):
        job_budget.mc_seconds(tank(0.2), 1e6, "numpy")


# -- item 3: a render estimates its time and memory ---------------------------------------------------
def test_render_of_8192_pixels_prints_its_estimate_and_stops(capsys):
    """The trial: ``render cloud --width 8192`` printed nothing for 240 s and held 5.5 GB when stopped.
    Its estimate (about 25 min and 9.6 GB here) is beyond the 15 min limit: refused before the scene
    is built."""
    err = _refused(capsys, ["render", "cloud", "--width", "8192"], "estimate: about", "min", "GB", "--yes")
    assert "67,108,864 pixels x 4 spp" in err and "nothing has run" in err


def test_render_beyond_the_limit_starts_with_yes_and_a_small_one_without_a_word(capsys):
    with pytest.raises(Started):
        main(["render", "cloud", "--width", "8192", "--yes"])
    assert "estimate: about" in capsys.readouterr().err
    with pytest.raises(Started):  # the cloud's diffuse solve alone is 9 s: a small render of the room
        main(["render", "room", "--width", "64"])
    assert capsys.readouterr().err == ""


def test_a_render_reports_each_phase_as_it_starts():
    """The trial's render printed nothing while it worked: the renderer names each light's phases in
    order (what ``mspsf render`` shows on its progress line when the job is estimated over 10 s)."""
    from mspsf.render.renderer import RenderSettings, render

    phases: list[str] = []
    render(mspsf.render.scenes.SCENES["spot"](8, 8, 8), RenderSettings(resolution=8), on_phase=phases.append)
    lights = phases[0].split(":")[0].split(" of ")[1]
    expected = [
        f"light 1 of {lights}: {p}" for p in ("light volume", "single scattering", "multiple scattering")
    ]
    assert phases[:3] == expected, phases


def test_the_render_estimate_grows_with_its_inputs():
    """Time and memory grow with pixels, samples, voxels; the diffuse solve only with multiple
    scattering; volpath's time with its samples and the scene's optical depth (cloud over haze)."""
    from mspsf.render.cost import render_estimate, volpath_estimate

    def estimate(pixels=128**2, spp=4, light=64**3, grid=64**3, multiple=True):
        return render_estimate("cloud", pixels, spp, light_voxels=light, grid_voxels=grid, multiple=multiple)

    base = estimate()
    for bigger in (estimate(pixels=256**2), estimate(spp=16), estimate(light=128**3), estimate(grid=128**3)):
        assert bigger.seconds > base.seconds and bigger.memory_bytes > base.memory_bytes
    assert estimate(multiple=False).seconds < base.seconds
    assert volpath_estimate("cloud", 4096, 512).seconds > volpath_estimate("haze", 4096, 512).seconds
    assert volpath_estimate("cloud", 4096, 0).seconds == 0


def test_the_render_report_estimates_every_render_and_reference(monkeypatch, tmp_path):
    """``render-report`` renders each scene 1 + len(READINGS) + SHORTCUT_RENDERS times beside two volpath
    references: its estimate counts them (more scenes, more pixels: longer), before any of it runs."""
    from mspsf.render.renderer import RenderSettings
    from mspsf.runs.render_comparison import psf_estimate, volpath_estimate_of_scenes

    monkeypatch.setenv("MSPSF_STORE", str(tmp_path / "store"))
    makers = mspsf.render.scenes.SCENES  # build_scene itself is the fixture's stand-in
    monkeypatch.setattr(mspsf.runs.render_comparison, "build_scene", lambda name, *size: makers[name](*size))

    def seconds(scenes, width=64):
        psf = psf_estimate(scenes, RenderSettings(), width, 8)
        return psf.seconds, volpath_estimate_of_scenes(scenes, width, 8, 256, 4).seconds

    one, two, wide = seconds(["haze"]), seconds(["haze", "cloud"]), seconds(["haze"], 128)
    assert two[0] > one[0] and two[1] > one[1] and wide[0] > one[0] and wide[1] > one[1]


def test_a_render_report_beyond_the_limit_builds_no_scene(capsys, monkeypatch):
    """The PSF renders' estimate is said before any scene is built (finding the references' cache
    entries builds each scene, which takes minutes on a 512^3 grid)."""
    monkeypatch.setattr(mspsf.runs.render_comparison, "build_scene", _start)
    _refused(capsys, ["render-report", "--width", "4096", "--grid", "512"], "estimate: about", "--yes")


def test_a_render_report_is_judged_on_its_renders_and_references_together(capsys, monkeypatch):
    """Renders and references each under the 15 min limit, together over it: refused, in one line."""
    half = job_budget.JobEstimate("part", 0.6 * job_budget.TIME_LIMIT_S)
    monkeypatch.setattr(mspsf.runs.render_comparison, "psf_estimate", lambda *args: half)
    monkeypatch.setattr(mspsf.runs.render_comparison, "volpath_estimate_of_scenes", lambda *args: half)
    monkeypatch.setattr(mspsf.runs.render_comparison, "run_render_comparison", _start)
    _refused(capsys, ["render-report"], "estimate: about 18 min", "part; part", "nothing has run")


def test_cached_volpath_references_are_not_estimated_again(monkeypatch, tmp_path):
    """``render --compare`` estimates only the references its cache lacks (full depth and two events)."""
    from mspsf.render.mitsuba_ref import reference_path
    from mspsf.render.side_by_side import REFERENCE_RUNS, uncached_reference_spp

    monkeypatch.setenv("MSPSF_STORE", str(tmp_path / "store"))
    scene = mspsf.render.scenes.SCENES["haze"](16, 16, 8)  # not build_scene: the fixture replaced it
    assert uncached_reference_spp(scene, 64, 2) == 2 * 64 * 2
    path = reference_path(scene, 64, 2, *REFERENCE_RUNS[0])
    path.parent.mkdir(parents=True)
    path.write_bytes(b"")
    assert uncached_reference_spp(scene, 64, 2) == 64 * 2


def test_memory_beyond_the_limit_is_refused():
    too_much = job_budget.JobEstimate("x", 1.0, memory_bytes=job_budget.physical_memory_bytes())
    with pytest.raises(job_budget.JobTooLarge, match="memory"):
        job_budget.announce(too_much, go_on=False)
    job_budget.announce(too_much, go_on=True)


# -- items 5 and 6: the verdict in one line; unresolved entries said before the work -----------------
def _check(status: str) -> CheckResult:
    nan = math.nan
    return CheckResult("q", status, 1.0, Estimate(1.0, 0.9, 1.1), nan, nan, nan, nan, message=status)


def test_the_verdict_is_one_line_with_counts_and_the_report():
    job = mspsf.runs.validate_job
    summary = {"verdict": job.verdict_counts([_check("pass")] * 3, []), "seconds": 12.0}
    line = job.verdict_line(summary, Path("r/index.html"))
    assert line == "PASS: 3 of 3 checked quantities as the reference run; report: r/index.html (12 s)"
    checks = [_check("pass"), _check("fail"), _check("informational")]
    verdict = job.verdict_counts(checks, ["a", "DISAGREEMENT"])
    assert verdict.startswith("FAIL: 1 of 2 checked quantities") and "1 disagreement of the" in verdict


def test_fewer_photons_say_which_entries_will_not_resolve(capsys):
    """The trial: ``-n 2e6`` failed after 126 s with 5 unresolved entries the reference file predicts."""
    references = load_reference_file(REFERENCE_FILE)
    assert predicted_unresolved(references, QUICK_PHOTONS) == {}
    unresolved = predicted_unresolved(references, 2e6)
    assert unresolved and all(QUICK_PHOTONS / 4 < n < 2 * QUICK_PHOTONS for n in unresolved.values())
    mspsf.runs.validate_job._say_unresolved(references, 2_000_000)
    err = capsys.readouterr().err
    assert f"{len(unresolved)} checked quantities are predicted unresolved" in err
    assert f"--photons {max(unresolved.values()):.2g}" in err


# -- items 7, 10-13: messages ------------------------------------------------------------------------
def test_an_interrupted_mc_does_not_promise_a_store(capsys, monkeypatch):
    """The trial: Ctrl-C of ``mc`` said "finished pieces are kept in the store"; mc has no store."""

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(mspsf.mc, "simulate", interrupted)
    assert main(["mc", "-b", "0.2", "-n", "100", "-q"]) == 130
    err = capsys.readouterr().err
    assert "nothing was saved" in err and "store" not in err


def test_batches_help_states_the_accepted_range(capsys):
    """The trial: the help said ">= 2"; 2 is refused ("valid: an integer 3 to 1000")."""
    (validate,) = [
        action.choices["validate"] for action in build_parser()._actions if getattr(action, "choices", None)
    ]
    (batches,) = [a for a in validate._actions if "--batches" in a.option_strings]
    assert "3 to 1000" in batches.help
    _refused(capsys, ["validate", "-q", "--batches", "2"], "an integer 3 to 1000")


def test_output_cut_short_by_the_reader_is_silent():
    """The trial: ``mspsf model ... | head -1`` printed "[Errno 32] Broken pipe" and exited 1."""
    command = f"{sys.executable} -m mspsf.cli model -S $(seq 1 3000) | head -1; exit ${{PIPESTATUS[0]}}"
    proc = subprocess.run(["bash", "-c", command], capture_output=True, text=True)
    assert proc.stdout.startswith("medium:") and proc.stdout.count("\n") == 1
    assert proc.stderr == "" and proc.returncode == 141, (proc.returncode, proc.stderr)


@pytest.mark.parametrize(
    ("argv", "expected", "not_expected"),
    [
        (["-o", "."], "is an existing folder", "not a file name"),
        (["-o", "/proc/x.nc"], "no file can be written in", "No such file or directory)\n"),
        (["--density", "text.npy"], "no .npy header", "allow_pickle"),
        (["--density", "negative.npy"], "minimum = -1 is negative", "np.float64"),
    ],
)
def test_messages_say_what_is_wrong(capsys, argv, expected, not_expected):
    """The trial's item 12: each message named the wrong cause or showed a Python repr."""
    Path("text.npy").write_text("not an array\n")
    np.save("negative.npy", -np.ones((2, 2, 2)))
    err = _refused(capsys, ["mc", "-b", "0.2", "-n", "100", "-q", *argv], expected)
    assert not_expected not in err


def test_truncation_warning_is_one_line_without_source(tmp_path):
    """The trial: the truncation warning printed a line of Python source after the message."""
    argv = ["mc", "-b", "1", "-n", "200", "-q", "--max-events", "2", "--length", "20", "-o", "t.nc"]
    proc = subprocess.run(
        [sys.executable, "-m", "mspsf.cli", *argv], capture_output=True, text=True, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("mspsf: warning: 200 of 200 photons")


def test_model_says_where_it_is_outside_its_range(capsys):
    """The trial: ``-b 0`` printed "8/b = inf mm"; ``-b 1e3`` an FWHM of 1301 mm with no word."""
    assert main(["model", "-b", "0"]) == 0
    out = capsys.readouterr().out
    assert "inf mm" not in out and "no scattering" in out
    assert main(["model", "-b", "1e3"]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert all(row.endswith("outside") for row in rows) and "outside its range" in out
    assert main(["model"]) == 0
    assert "outside" not in capsys.readouterr().out


# -- items 14 and 15: help without jargon, a README for newcomers ------------------------------------
README = Path(__file__).resolve().parents[1] / "README.md"


def test_every_command_in_the_readme_parses():
    """A README command with a stale flag or subcommand fails here, not in a newcomer's shell."""
    commands = [
        shlex.split(line.split("#")[0])
        for line in README.read_text().splitlines()
        if line.startswith("    mspsf ")
    ]
    assert len(commands) >= 8
    for argv in commands:
        build_parser().parse_args(argv[1:])


SUBCOMMANDS = ("mc", "validate", "sweep", "model", "render", "render-report", "export-scene")


def test_the_readme_is_short_and_has_its_two_set_up_commands():
    text = README.read_text()
    assert len(text.splitlines()) <= 150
    assert "    bash bootstrap.sh run " in text and "    bash bootstrap.sh test " in text


@pytest.mark.parametrize("command", [[], *([c] for c in SUBCOMMANDS)])
def test_every_help_prints_and_speaks_without_the_papers_line_numbers(capsys, command):
    """Each subcommand's ``--help`` exits 0 (a "%" in a help text once made argparse raise TypeError
    for ``mc``, ``validate`` and ``sweep``) and has no "line 13" jargon."""
    with pytest.raises(SystemExit) as stop:
        main([*command, "--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert "usage: mspsf" in out and "line 13" not in out
