"""``mspsf render-report``: every procedural scene beside volpath, the readings of line 13, the shortcuts.

For each scene (:data:`mspsf.render.scenes.SCENES`): :func:`~mspsf.render.side_by_side.compare_scene`
at the default reading (images, side-by-side figure, ``SCENE/metrics.json``), then
:func:`~mspsf.render.side_by_side.compare_readings` for :data:`READINGS` and
:func:`~mspsf.render.shortcuts.measure_shortcuts`. Writes ``summary.json``, ``readings.json``,
``shortcuts.json`` and the HTML report (:func:`mspsf.reports.render_report.write_render_report`), which
also embeds ``tradeoff.png`` when ``benchmarks/render_tradeoff.py`` has written it into the same folder.
Volpath references are cached in the store, so a rerun (or a resumed interrupted run) only redoes the
fast PSF side.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from mspsf import cli_checks, job_budget
from mspsf.render.cli_job import check_image_arguments
from mspsf.render.compare import rmse_text
from mspsf.render.cost import STARTUP_S, render_estimate, volpath_estimate
from mspsf.render.mitsuba_ref import reference_cache
from mspsf.render.renderer import MSWeight, RenderSettings
from mspsf.render.scenes import SCENES, build_scene
from mspsf.render.shortcuts import measure_shortcuts
from mspsf.render.side_by_side import compare_readings, compare_scene, uncached_reference_spp
from mspsf.reports.render_report import write_render_report

__all__ = ["READINGS", "add_render_report_arguments", "main_render_report", "run_render_comparison"]

READINGS = (MSWeight.paper(), MSWeight.both_legs(), MSWeight.corrected(), MSWeight.ordinates())
"""Algorithm 2 as printed, the similarity transport on both legs (the camera leg's events counted twice
near a small light), the corrected reading (the camera leg exact, no diffuse light: too dark in dense
media) and the default, each with its own source (docs/renderer.md; the retired readings' numbers are
there)."""


def add_render_report_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mspsf render-report``."""
    parser.add_argument("--width", type=int, default=64, help="image width and height, pixels (default 64)")
    parser.add_argument("--grid", type=int, default=32, help="density grid voxels per axis (default 32)")
    parser.add_argument("--resolution", type=int, default=64, help="light volume voxels along the box (64)")
    parser.add_argument("--spp", type=int, default=4, help="PSF camera samples per pixel (default 4)")
    parser.add_argument("--ref-spp", type=int, default=256, help="volpath spp per batch (default 256)")
    parser.add_argument("--ref-batches", type=int, default=4, help="volpath batches (default 4)")
    parser.add_argument("--scenes", default=",".join(SCENES), help="comma-separated names (default all)")
    parser.add_argument("--out", type=Path, default=Path("reports/render"), help="output folder")
    job_budget.add_yes_argument(parser)


SHORTCUT_RENDERS = 16
"""PSF renders :func:`mspsf.render.shortcuts.measure_shortcuts` makes per scene (at most five settings,
three repeats each, and the pyramid's uncut render)."""


def psf_estimate(
    scenes: list[str], settings: RenderSettings, width: int, grid: int
) -> job_budget.JobEstimate:
    """The PSF renders of :func:`run_render_comparison`: per scene the default render, one per reading
    of :data:`READINGS` and :data:`SHORTCUT_RENDERS` (a render's cost does not depend on the scene)."""
    renders = 1 + len(READINGS) + SHORTCUT_RENDERS
    one = render_estimate("each scene", width * width, settings.spp, light_voxels=settings.resolution**3,
                          grid_voxels=grid**3)  # fmt: skip
    seconds = STARTUP_S + len(scenes) * renders * (one.seconds - STARTUP_S)
    what = f"render-report: {renders} PSF renders of each of {len(scenes)} scenes at {width}x{width}"
    return job_budget.JobEstimate(what, seconds, one.memory_bytes)


def volpath_estimate_of_scenes(
    scenes: list[str], width: int, grid: int, ref_spp: int, ref_batches: int
) -> job_budget.JobEstimate:
    """The volpath references of :func:`run_render_comparison` not yet cached (each scene is built to
    find its references' cache entries)."""
    seconds = 0.0
    for name in scenes:
        spp = uncached_reference_spp(build_scene(name, width, width, grid), ref_spp, ref_batches)
        seconds += volpath_estimate(name, width * width, spp).seconds
    return job_budget.JobEstimate(
        f"render-report: the volpath references not cached of {len(scenes)} scenes", seconds
    )


def run_render_comparison(
    scenes: list[str],
    settings: RenderSettings,
    out: Path,
    width: int = 64,
    grid: int = 32,
    ref_spp: int = 256,
    ref_batches: int = 4,
) -> dict[str, Any]:
    """Compare every scene in ``scenes``; write the JSON files and the report into ``out``."""
    unknown = [name for name in scenes if name not in SCENES]
    if unknown:
        raise ValueError(f"scenes = {','.join(unknown)!r} unknown; valid: {', '.join(SCENES)}")
    out.mkdir(parents=True, exist_ok=True)
    summary: dict[str, Any] = {}
    readings: list[dict[str, Any]] = []
    shortcuts: list[dict[str, Any]] = []
    for number, name in enumerate(scenes, 1):
        t = time.perf_counter()
        scene = build_scene(name, width, width, grid)
        m = compare_scene(scene, settings, out / name, ref_spp, ref_batches)
        summary[name] = {k: m[k] for k in ("whole", "single", "multiple", "psf_seconds", "reference")}
        readings += compare_readings(scene, settings, READINGS, ref_spp, ref_batches)
        shortcuts += measure_shortcuts(scene, settings)
        for filename, content in (("summary", summary), ("readings", readings), ("shortcuts", shortcuts)):
            (out / f"{filename}.json").write_text(json.dumps(content, indent=2, default=float))
        parts = "; ".join(
            f"{part} RMSE {rmse_text(m[part])} bias {m[part]['rel_bias']:+.3f}"
            for part in ("whole", "single", "multiple")
        )
        print(
            f"[{number}/{len(scenes)}] {name}: {time.perf_counter() - t:.0f} s "
            f"(PSF {m['psf_seconds']:.2f} s, volpath {m['reference']['seconds_full']:.0f} s); {parts}",
            flush=True,
        )
    report = write_render_report(out)
    return {"summary": summary, "readings": readings, "shortcuts": shortcuts, "report": report}


def main_render_report(args: argparse.Namespace) -> int:
    """Run ``mspsf render-report``; returns the exit status (0)."""
    check_image_arguments(args)
    scenes = [name.strip() for name in args.scenes.split(",") if name.strip()]
    unknown = [name for name in scenes if name not in SCENES]
    if not scenes or unknown:
        raise ValueError(
            f"--scenes = {args.scenes!r} is not valid; valid: a comma-separated list of {', '.join(SCENES)}"
        )
    cli_checks.writable_folder(args.out, "--out")
    cli_checks.writable_folder(reference_cache(), "MSPSF_STORE (volpath reference cache)")
    settings = RenderSettings(resolution=args.resolution, spp=args.spp)
    psf = psf_estimate(scenes, settings, args.width, args.grid)
    job_budget.refuse_if_too_large(psf, go_on=args.yes)  # before any scene is built
    volpath = volpath_estimate_of_scenes(scenes, args.width, args.grid, args.ref_spp, args.ref_batches)
    job_budget.announce(psf + volpath, go_on=args.yes)
    result = run_render_comparison(
        scenes, settings, args.out, args.width, args.grid, args.ref_spp, args.ref_batches
    )
    print(f"report: {result['report']}")
    return 0
