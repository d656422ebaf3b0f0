"""Timings of the PSF renderer (item 5's two targets): the light pyramid of a 128^3 volume and a
512x512 multiple-scattering image, on this machine. Prints seconds; not a pass/fail test.

Usage: python benchmarks/render_timings.py [--scene plume] [--width 512] [--resolution 128] [--spp 1]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import mspsf  # noqa: F401
from mspsf.render.pyramid import build_pyramid
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scenes import build_scene


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scene", default="plume")
    p.add_argument("--width", type=int, default=512)
    p.add_argument("--resolution", type=int, default=128)
    p.add_argument("--grid", type=int, default=128)
    p.add_argument("--spp", type=int, default=1)
    args = p.parse_args()
    volume = np.random.default_rng(0).random((args.resolution,) * 3).astype(np.float32)
    t = time.perf_counter()
    pyr = build_pyramid(volume, 1.0, 1e9)
    print(f"pyramid of {args.resolution}^3 (all {len(pyr.levels)} levels): {time.perf_counter() - t:.3f} s")
    scene = build_scene(args.scene, args.width, args.width, args.grid)
    for repeat in range(2):  # the first run includes Dr.Jit's kernel compilation
        r = Renderer(scene, RenderSettings(resolution=args.resolution, spp=args.spp, seed=repeat))
        t = time.perf_counter()
        data = r.prepare_light(0)
        t_pre = time.perf_counter() - t
        t = time.perf_counter()
        r.single(0)
        t_ss = time.perf_counter() - t
        t = time.perf_counter()
        r.multiple(0)
        t_ms = time.perf_counter() - t
        print(
            f"run {repeat}: {args.scene} {args.width}x{args.width} spp {args.spp}, light grid "
            f"{r.grid.dims}: Algorithm 1 {t_pre:.2f} s (pyramid alone of it: {len(data.pyramid.levels)} "
            f"levels), single {t_ss:.2f} s, multiple {t_ms:.2f} s"
        )


if __name__ == "__main__":
    main()
