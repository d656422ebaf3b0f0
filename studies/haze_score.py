"""The haze scored against volpath with references long enough to resolve its error.

    .venv/bin/python studies/haze_score.py --width 16 --ref-spp 262144
    .venv/bin/python studies/haze_score.py --width 256 --spp 8 --ref-spp 16384 --batches 16 \
        --direct-spp 0 --ms-spp 0              # the whole image at the render report's 256x256 setting
    .venv/bin/python studies/haze_score.py --width 256 --spp 8 --ref-spp 16384 --batches 16 \
        --direct-spp 0 --ms-spp 1024 --ms-batches 16   # and its multiple scattering

The haze (the room at 1/250 of its density, optical depth 0.0022 across) has too little light per
camera sample for `mspsf render-report`'s references (at 256x256 with 4 x 512 spp their noise is 0.61
of the image, five times the PSF's error). Here the references are long: volpath full and
``max_depth = 2`` (cached, independent seeds 1 and 2, ``--batches`` batches each; ``--direct-spp 0``
skips the second). The multiple scattering alone comes from the forced-collision path tracer
(:func:`mspsf.render.collision_reference.forced_collision_orders`, orders 1-3, seed 3, ``--ms-spp``
per batch, ``--ms-batches``; ``--ms-spp 0`` skips it): volpath's same-seed difference gave +-101 % at
8 x 4096 spp here, since its second scattering events are rare and bright. The PSF renders at
``--spp`` with the render report's settings (light grid 64^3, the default diffuse grid; 8 spp at
256x256; at 16x16 use 64: at 8 its own jitter noise is 0.10 of the image).
Printed: the default reading's whole-image relative RMSE (reference noise subtracted, with one standard
error of that estimate: :func:`mspsf.render.compare.rmse_standard_error`) and bias, the single-
scattering image against ``max_depth = 2``, and the multiple scattering with the renderer's skip (the
default: below 0.01 expected events the term is skipped) and without it (``ms_skip = 0``), each with its
bias, the batches' 95 % interval (Student t at ``--ms-batches - 1`` degrees of freedom; it misses the
forced collisions' heavy tail: ``--ms-repeats K`` gives the seeds' interval over K + 1 references,
which is the one to report) and its verdict against issue 24's +-5 %,
the spp that interval would need, the multiple scattering's share of the image, and the whole image
against the forced collisions' orders 1-3 (a point light: the sphere's pixels are masked). ``--out
FILE`` writes the numbers as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from scipy import stats

from mspsf import cli_checks
from mspsf.render.collision_reference import forced_collision_orders
from mspsf.render.compare import image_metrics, rmse_standard_error, rmse_text
from mspsf.render.mitsuba_ref import reference
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import RenderScene
from mspsf.render.scenes import build_scene
from mspsf.render.side_by_side import light_mask

MS_BOUND = 0.05
"""Issue 24's bound on the multiple-scattering bias at 256x256 (relative): resolved only if the 95 %
interval's half-width is inside it."""


def ms_verdict(metrics: dict, ms_spp: int, batches: int) -> dict:
    """The multiple-scattering bias's 95 % interval (Student t at ``batches - 1`` degrees of freedom),
    resolved or not against :data:`MS_BOUND`, and the total spp per pixel (``ms_spp``: the reference's
    batches x spp) the interval would need (None when the reference has no multiple scattering to give
    an error: unresolved)."""
    half = stats.t.ppf(0.975, batches - 1) * metrics["rel_bias_err"]
    needed = int(np.ceil(ms_spp * (half / MS_BOUND) ** 2)) if np.isfinite(half) else None
    return {
        "bias": metrics["rel_bias"],
        "half_width_95": half,
        "resolved": bool(half <= MS_BOUND),
        "spp_needed": needed,
    }


def _line(label: str, metrics: dict) -> str:
    return (
        f"{label}: relative RMSE {rmse_text(metrics)} (raw {metrics['rel_rmse_raw']:.3f}, reference noise "
        f"{metrics['ref_noise_rmse']:.3f}); bias {metrics['rel_bias']:+.4f} +- {metrics['rel_bias_err']:.4f}"
    )


def _arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=16, help="image width and height, pixels (>= 4)")
    parser.add_argument("--ref-spp", type=int, default=262144, help="volpath spp per batch (>= 1)")
    parser.add_argument("--direct-spp", type=int, default=None, help="max_depth = 2 spp per batch (0 skips)")
    parser.add_argument("--ms-spp", type=int, default=1024, help="forced-collision spp per batch (0 skips)")
    parser.add_argument("--batches", type=int, default=4, help="batches per volpath reference (>= 2)")
    parser.add_argument("--ms-batches", type=int, default=None, help="batches of the MS reference (>= 2)")
    parser.add_argument(
        "--ms-repeats", type=int, default=0, help="more MS references (new seeds): the seeds' interval"
    )
    parser.add_argument("--spp", type=int, default=64, help="PSF camera samples per pixel (>= 1)")
    parser.add_argument("--store", default=None, help="reference cache folder (default $MSPSF_STORE)")
    parser.add_argument("--out", type=Path, default=None, help="write the numbers to this JSON file")
    args = parser.parse_args()
    args.direct_spp = args.ref_spp if args.direct_spp is None else args.direct_spp
    args.ms_batches = args.batches if args.ms_batches is None else args.ms_batches
    if args.width < 4 or min(args.ref_spp, args.spp) < 1 or min(args.direct_spp, args.ms_spp) < 0:
        parser.error("valid: --width >= 4, --ref-spp, --spp >= 1, --direct-spp, --ms-spp >= 0")
    if args.ms_repeats < 0:
        parser.error(f"--ms-repeats {args.ms_repeats}: valid >= 0")
    if min(args.batches, args.ms_batches) < 2:
        parser.error("valid: --batches, --ms-batches >= 2")
    if args.out is not None:
        try:
            cli_checks.writable_file(args.out, "--out")
        except ValueError as error:
            parser.error(str(error))
    return args


def main() -> None:
    args = _arguments()
    if args.store:
        os.environ["MSPSF_STORE"] = args.store
    scene = build_scene("haze", args.width, args.width, 32)

    def psf_render(ms_skip: float):
        return Renderer(scene, RenderSettings(resolution=64, spp=args.spp, ms_skip=ms_skip)).render()

    psf = psf_render(0.01)
    mask = light_mask(psf.emission, scene)
    out: dict = {"width": args.width, "psf_spp": args.spp, "batches": args.batches}
    t = time.perf_counter()
    full = reference(scene, args.ref_spp, args.batches, max_depth=-1, seed=1)
    print(f"full reference: {time.perf_counter() - t:.0f} s ({args.batches} x {args.ref_spp} spp)")
    whole = image_metrics(psf.total, full.mean, full.stderr, mask)
    whole["rel_rmse_err"] = rmse_standard_error(psf.total, full.mean, full.stderr, full.batches, mask)
    out |= {"ref_spp": args.ref_spp, "ref_seconds": full.seconds, "whole": whole}
    print(_line("whole image, default", whole) + f"; RMSE's standard error {whole['rel_rmse_err']:.3f}")
    if args.direct_spp:
        direct = reference(scene, args.direct_spp, args.batches, max_depth=2, seed=2)
        out["single"] = image_metrics(psf.emission + psf.single, direct.mean, direct.stderr, mask)
        print(_line("single scattering vs max_depth = 2", out["single"]))
    if not args.ms_spp:
        _write(args.out, out)
        return
    t = time.perf_counter()
    orders = forced_collision_orders(scene, args.ms_spp, args.ms_batches, orders=3, seed=3)
    ms_ref = orders.summed(2)
    ms_total = args.ms_spp * args.ms_batches
    third = float(np.sum(orders.mean[2][mask]) / np.sum(orders.mean[1][mask]))
    print(
        f"MS reference (forced collisions): {time.perf_counter() - t:.0f} s ({args.ms_batches} x "
        f"{args.ms_spp} spp); the third order is {third:.2e} of the second"
    )
    scattered = orders.summed(1)
    against = image_metrics(psf.total, psf.emission + scattered.mean, scattered.stderr, mask)
    against["rel_rmse_err"] = rmse_standard_error(
        psf.total, psf.emission + scattered.mean, scattered.stderr, args.ms_batches, mask
    )
    out["whole_against_forced_collisions"] = against
    print(
        _line("whole image, default, against the forced collisions", against)
        + f"; RMSE's standard error {against['rel_rmse_err']:.4f}"
    )
    share = float(np.sum(ms_ref.mean[mask]) / np.sum(full.mean[mask]))
    share_err = float(np.sqrt(np.sum(ms_ref.stderr[mask] ** 2)) / np.sum(full.mean[mask]))
    out |= {"ms_spp": args.ms_spp, "ms_batches": args.ms_batches, "ms_seconds": ms_ref.seconds}
    out["third_over_second_order"] = third
    out |= {"ms_share": share, "ms_share_err": share_err}
    print(f"multiple scattering (forced collisions): {share:.5f} +- {share_err:.5f} of the image")
    computed = psf_render(0.0)
    for skip, res in ((0.01, psf), (0.0, computed)):
        m = image_metrics(res.multiple, ms_ref.mean, ms_ref.stderr, mask)
        verdict = ms_verdict(m, ms_total, args.ms_batches)
        out[f"multiple_ms_skip_{skip}"] = m | verdict
        print(
            _line(f"multiple scattering, ms_skip {skip}", m)
            + f"; 95 % interval +-{verdict['half_width_95']:.3f}: "
            + ("resolved" if verdict["resolved"] else "unresolved")
            + f" against +-{MS_BOUND:.0%} ("
            + (
                f"+-{MS_BOUND:.0%} would need {verdict['spp_needed']} spp)"
                if verdict["spp_needed"] is not None
                else "no multiple scattering in the reference: more spp)"
            )
        )
    if args.ms_repeats:
        first = out["multiple_ms_skip_0.0"] | {"rmse": against["rel_rmse"]}
        out["over_seeds"] = seed_interval(scene, (psf, computed), mask, args, first)
    _write(args.out, out)


def seed_interval(
    scene: RenderScene, renders: tuple, mask: np.ndarray, args: argparse.Namespace, first: dict
) -> dict:
    """Over ``args.ms_repeats`` more forced-collision references (seeds 4, 5, ...) and the first one
    (``first``), the renders ``(default, ms_skip = 0)`` fixed: the multiple-scattering bias's mean and
    its 95 % interval from the seeds' spread (Student t), how often each run's batch interval covers
    the mean of the others, and the default's whole-image RMSE against each."""
    default, computed = renders
    runs = [(first["bias"], first["half_width_95"], first["rmse"])]
    for seed in range(4, 4 + args.ms_repeats):
        orders = forced_collision_orders(scene, args.ms_spp, args.ms_batches, orders=3, seed=seed)
        ref, scattered = orders.summed(2), orders.summed(1)
        metrics = image_metrics(computed.multiple, ref.mean, ref.stderr, mask)
        verdict = ms_verdict(metrics, args.ms_spp * args.ms_batches, args.ms_batches)
        whole = image_metrics(default.total, default.emission + scattered.mean, scattered.stderr, mask)
        runs.append((verdict["bias"], verdict["half_width_95"], whole["rel_rmse"]))
    biases, halves, rmses = np.array(runs).T
    n = len(biases)
    mean = float(biases.mean())
    half = float(stats.t.ppf(0.975, n - 1) * biases.std(ddof=1) / np.sqrt(n))
    others = (biases.sum() - biases) / (n - 1)
    covered = int(np.sum(np.abs(biases - others) <= halves))
    print(
        f"over {n} seeds: bias {mean:+.4f} +- {half:.4f} (95 %, Student t; the runs {biases.min():+.4f} to "
        f"{biases.max():+.4f}); each run's batch interval covers the mean of the others in {covered} of {n}; "
        f"the whole image's RMSE against each: {', '.join(f'{r:.3f}' for r in rmses)} (nan: unresolved)"
    )
    return {"mean_bias": mean, "half_width_95": half, "covered": covered, "biases": list(biases),
            "rmse": list(rmses)}  # fmt: skip


def _write(path: Path | None, out: dict) -> None:
    if path is not None:
        path.write_text(json.dumps(out, indent=2, default=float))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
