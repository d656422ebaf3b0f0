"""``mspsf render SCENE``: render one of the procedural scenes, optionally side by side with volpath.

The lead wires :func:`add_render_arguments` and :func:`main_render` into :mod:`mspsf.cli`.

Writes into ``--out`` (default ``reports/render/SCENE``): ``psf.exr`` (emission + single + multiple),
``single.exr``, ``multiple.exr`` (linear float), PNG previews, and ``render.json`` with timings.
With ``--compare`` also the volpath references (cached), the side-by-side figure and ``metrics.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from tqdm import tqdm

from mspsf import cli_checks, job_budget
from mspsf.render.compare import rmse_text
from mspsf.render.cost import render_estimate, volpath_estimate
from mspsf.render.mitsuba_ref import reference_cache
from mspsf.render.scenes import SCENES
from mspsf.render.weights import SOURCES, MSWeight

__all__ = ["add_render_arguments", "main_render", "reading"]


def add_render_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``mspsf render`` arguments to ``parser``."""
    parser.add_argument("scene", choices=sorted(SCENES), help="which procedural scene")
    parser.add_argument("--width", type=int, default=128, help="image width in pixels (default 128)")
    parser.add_argument("--height", type=int, default=None, help="image height (default: the width)")
    parser.add_argument("--spp", type=int, default=4, help="PSF camera samples per pixel (default 4)")
    parser.add_argument("--resolution", type=int, default=64, help="light volume voxels along the box (64)")
    parser.add_argument("--grid", type=int, default=64, help="density grid voxels per axis (default 64)")
    parser.add_argument("--step-scale", type=float, default=1.0, help="factor on the MS step (default 1)")
    parser.add_argument("--no-multiple", action="store_true", help="single scattering only")
    parser.add_argument(
        "--reading", choices=MSWeight.READINGS, default="ordinates",
        help="how Algorithm 2's contribution is read (docs/renderer.md; default ordinates)",
    )  # fmt: skip
    parser.add_argument(
        "--source", choices=SOURCES, default=None,
        help="blur b L (eq16) or L with b at the sample (eq17); default: the reading's own",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, help="jitter seed (default 0)")
    parser.add_argument("--backend", choices=("llvm", "cuda"), default=None, help="Dr.Jit backend")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default reports/render/SCENE)")
    parser.add_argument("--compare", action="store_true", help="also render volpath references and metrics")
    parser.add_argument("--ref-spp", type=int, default=256, help="volpath spp per batch (default 256)")
    parser.add_argument("--ref-batches", type=int, default=4, help="volpath batches (default 4)")
    job_budget.add_yes_argument(parser)


MAX_PIXELS = 8192
"""The largest image side, pixels."""
MAX_VOXELS = 512
"""The most voxels per axis of a density grid or light volume (512^3 float32 is 0.5 GiB per copy)."""


def check_image_arguments(args: argparse.Namespace) -> None:
    """ValueError naming the option for an image width, grid, light volume or sample count out of
    range (the options `mspsf render` and `mspsf render-report` share)."""
    cli_checks.count(args.width, "--width", high=MAX_PIXELS)
    cli_checks.count(args.grid, "--grid", low=2, high=MAX_VOXELS)
    cli_checks.count(args.resolution, "--resolution", low=2, high=MAX_VOXELS)
    cli_checks.count(args.spp, "--spp", high=2**16)
    cli_checks.count(args.ref_spp, "--ref-spp", high=2**20)
    cli_checks.count(args.ref_batches, "--ref-batches", low=2, high=1000)


def check_render_arguments(args: argparse.Namespace) -> None:
    """ValueError naming the option for an image size, grid, sample count or step out of range."""
    check_image_arguments(args)
    if args.height is not None:
        cli_checks.count(args.height, "--height", high=MAX_PIXELS)
    if not (math.isfinite(args.step_scale) and args.step_scale > 0):
        raise ValueError(f"--step-scale = {args.step_scale!r} is not valid; valid: a finite factor > 0")
    cli_checks.seed(args.seed)


def reading(name: str, source: str | None = None) -> MSWeight:
    """The named reading ``name`` (:attr:`MSWeight.READINGS`) with ``source`` (None: its own)."""
    if name not in MSWeight.READINGS:
        raise ValueError(f"reading = {name!r}; valid: {', '.join(MSWeight.READINGS)}")
    maker = getattr(MSWeight, name)
    return maker() if source is None else maker(source)


def main_render(args: argparse.Namespace) -> int:
    """Run ``mspsf render``; returns the exit status (0). Bad values raise ValueError."""
    from mspsf.render.images import write_exr, write_png
    from mspsf.render.renderer import RenderSettings, render
    from mspsf.render.scenes import build_scene

    check_render_arguments(args)
    height = args.height or args.width
    out = cli_checks.writable_folder(args.out or Path("reports") / "render" / args.scene, "--out")
    if args.compare:
        cli_checks.writable_folder(reference_cache(), "MSPSF_STORE (volpath reference cache)")
    estimate = render_estimate(
        args.scene, args.width * height, args.spp, light_voxels=args.resolution**3,
        grid_voxels=args.grid**3, multiple=not args.no_multiple,
    )  # fmt: skip
    job_budget.refuse_if_too_large(estimate, go_on=args.yes)  # before the scene is built
    if not args.compare:
        job_budget.announce(estimate, go_on=args.yes)
    scene = build_scene(args.scene, args.width, height, args.grid)
    settings = RenderSettings(
        resolution=args.resolution,
        spp=args.spp,
        seed=args.seed,
        step_scale=args.step_scale,
        multiple=not args.no_multiple,
        ms_weight=reading(args.reading, args.source),
        backend=args.backend,
    )
    if args.compare:
        from mspsf.render.side_by_side import compare_scene, uncached_reference_spp

        volpath_spp = uncached_reference_spp(scene, args.ref_spp, args.ref_batches)
        volpath = volpath_estimate(args.scene, args.width * height, volpath_spp)
        job_budget.announce(estimate + volpath, go_on=args.yes)

        metrics = compare_scene(scene, settings, out, ref_spp=args.ref_spp, ref_batches=args.ref_batches)
        for part in ("whole", "single", "multiple"):
            m = metrics[part]
            print(f"{args.scene} {part}: rel RMSE {rmse_text(m, 4)}, rel bias {m['rel_bias']:+.4f} "
                  f"+- {m['rel_bias_err']:.4f}")  # fmt: skip
        print(f"wrote {out}")
        return 0
    long = estimate.seconds >= job_budget.SILENT_BELOW_S
    with tqdm(bar_format="{desc} [{elapsed}]", file=sys.stderr, disable=not long) as bar:

        def phase(text: str) -> None:
            bar.set_description_str(f"render {args.scene}: {text}")

        result = render(scene, settings, on_phase=phase)
        phase("writing the images")
        out.mkdir(parents=True, exist_ok=True)
        images = {"psf": result.total, "single": result.emission + result.single, "multiple": result.multiple}
        for name, img in images.items():
            write_exr(out / f"{name}.exr", img)
            write_png(out / f"{name}.png", img)
    info = {"scene": scene.name, "timings_s": result.timings, **result.info}
    (out / "render.json").write_text(json.dumps(info, indent=2))
    t = result.timings
    print(
        f"{args.scene}: {args.width}x{height}, precompute {t['precompute']:.2f} s, "
        f"single {t['single']:.2f} s, multiple {t['multiple']:.2f} s; wrote {out}"
    )
    return 0
