"""All five scenes side by side with volpath: images, figures and metrics (item 4 of the render issue).

Usage: python benchmarks/render_side_by_side.py [--width 64] [--ref-spp 256] [--ref-batches 4]
       [--scenes room,spot,...] [--out reports/render]

Writes reports/render/SCENE/{side_by_side.png, metrics.json, *.exr, *.png}, reports/render/summary.json
and reports/render/index.html (every scene side by side, the trade-off figure when present).
References are cached in $MSPSF_STORE/render (default store/render), so a rerun only redoes the PSF side.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import mspsf  # noqa: F401  (libLLVM before Dr.Jit)
from mspsf.render.renderer import RenderSettings
from mspsf.render.scenes import SCENES, build_scene
from mspsf.render.side_by_side import compare_scene
from mspsf.reports.render_report import write_render_report


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--width", type=int, default=64)
    p.add_argument("--grid", type=int, default=32)
    p.add_argument("--resolution", type=int, default=64)
    p.add_argument("--spp", type=int, default=4)
    p.add_argument("--ref-spp", type=int, default=256)
    p.add_argument("--ref-batches", type=int, default=4)
    p.add_argument("--scenes", default=",".join(SCENES))
    p.add_argument("--out", type=Path, default=Path("reports/render"))
    args = p.parse_args()
    summary = {}
    for name in args.scenes.split(","):
        t = time.perf_counter()
        scene = build_scene(name, args.width, args.width, args.grid)
        settings = RenderSettings(resolution=args.resolution, spp=args.spp)
        m = compare_scene(scene, settings, args.out / name, args.ref_spp, args.ref_batches)
        summary[name] = {k: m[k] for k in ("whole", "single", "multiple", "psf_seconds", "reference")}
        print(
            f"{name}: {time.perf_counter() - t:.0f} s; PSF {m['psf_seconds']:.2f} s, volpath "
            f"{m['reference']['seconds_full']:.0f} s; "
            + "; ".join(
                f"{part} RMSE {m[part]['rel_rmse']:.3f} (raw {m[part]['rel_rmse_raw']:.3f}) bias "
                f"{m[part]['rel_bias']:+.3f}+-{m[part]['rel_bias_err']:.3f}"
                for part in ("whole", "single", "multiple")
            ),
            flush=True,
        )
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    print(f"report: {write_render_report(args.out)}")


if __name__ == "__main__":
    main()
