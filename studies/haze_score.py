"""The haze scored against volpath on a small image with enough samples to resolve its error.

    .venv/bin/python studies/haze_score.py --width 16 --ref-spp 262144 --ms-spp 32768

The haze (the room at 1/250 of its density, optical depth 0.0022 across) has too little light per
camera sample for `mspsf render-report`'s references (at 64x64 with 4 x 8192 spp its whole-image error
was below the reference noise). Here the image is small and the references long: volpath full and
``max_depth = 2`` (cached, independent seeds, ``--batches`` batches each) and the multiple scattering
alone by the same-seed difference (:func:`mspsf.render.mitsuba_ref.multiple_reference`, not cached;
at 65536 spp per batch its same-path check fails on this scene, so the default is 32768). The PSF
renders at ``--spp`` (64: at 8 its own jitter noise is 0.10 of the image on 16x16 pixels).
Printed: the default reading's whole-image relative RMSE (reference noise subtracted) and bias, the
single-scattering image against ``max_depth = 2``, and the multiple scattering with the renderer's
skip (the default: below 0.01 expected events the term is skipped) and without it, each with its
bias and its share of the image. Mean relative bias errors are one standard error.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from mspsf.render.compare import image_metrics, rmse_text
from mspsf.render.mitsuba_ref import multiple_reference, reference
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scenes import build_scene
from mspsf.render.side_by_side import light_mask

MS_BOUND = 0.25
"""Issue 13's bound on the multiple-scattering bias: resolved only if two standard errors are inside."""


def _line(label: str, metrics: dict) -> str:
    return (
        f"{label}: relative RMSE {rmse_text(metrics)} (raw {metrics['rel_rmse_raw']:.3f}, reference noise "
        f"{metrics['ref_noise_rmse']:.3f}); bias {metrics['rel_bias']:+.4f} +- {metrics['rel_bias_err']:.4f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=16, help="image width and height, pixels (>= 4)")
    parser.add_argument("--ref-spp", type=int, default=262144, help="volpath spp per batch (>= 1)")
    parser.add_argument("--ms-spp", type=int, default=32768, help="spp per batch of the MS reference")
    parser.add_argument("--batches", type=int, default=4, help="batches per reference (>= 2)")
    parser.add_argument("--spp", type=int, default=64, help="PSF camera samples per pixel (>= 1)")
    parser.add_argument("--store", default=None, help="reference cache folder (default $MSPSF_STORE)")
    args = parser.parse_args()
    if args.width < 4 or min(args.ref_spp, args.ms_spp, args.spp) < 1 or args.batches < 2:
        parser.error("valid: --width >= 4, --ref-spp, --ms-spp, --spp >= 1, --batches >= 2")
    if args.store:
        os.environ["MSPSF_STORE"] = args.store
    scene = build_scene("haze", args.width, args.width, 32)
    t = time.perf_counter()
    full = reference(scene, args.ref_spp, args.batches, max_depth=-1, seed=1)
    direct = reference(scene, args.ref_spp, args.batches, max_depth=2, seed=2)
    ms_ref = multiple_reference(scene, args.ms_spp, args.batches, seed=3)
    spp = f"{args.batches} x {args.ref_spp} spp, MS {args.batches} x {args.ms_spp}"
    print(f"references: {time.perf_counter() - t:.0f} s ({spp})")
    results = {}
    for skip in (0.01, 0.0):
        results[skip] = Renderer(scene, RenderSettings(resolution=64, spp=args.spp, ms_skip=skip)).render()
    psf = results[0.01]
    mask = light_mask(psf.emission)
    print(_line("whole image, default", image_metrics(psf.total, full.mean, full.stderr, mask)))
    single = psf.emission + psf.single
    single_metrics = image_metrics(single, direct.mean, direct.stderr, mask)
    print(_line("single scattering vs max_depth = 2", single_metrics))
    share = float(np.sum(ms_ref.mean[mask]) / np.sum(full.mean[mask]))
    print(f"volpath's multiple scattering: {share:.4f} of the image")
    for skip, res in results.items():
        m = image_metrics(res.multiple, ms_ref.mean, ms_ref.stderr, mask)
        verdict = "unresolved" if 2 * m["rel_bias_err"] > MS_BOUND else "resolved"
        print(_line(f"multiple scattering, ms_skip {skip}", m) + f"; {verdict} against +-{MS_BOUND:.0%}")


if __name__ == "__main__":
    main()
