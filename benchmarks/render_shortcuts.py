"""Model only what the scene requires: the time each shortcut saves and the image change it causes.

1. Closed form for homogeneous media: the column to the light is ``length * 1`` instead of a marched
   integral (forced by giving the same medium as a 64^3 density grid of ones, marched at half a voxel).
2. Only the pyramid levels the scene can use (up to its largest blur width) instead of all levels.
3. Skipping a light that reaches no medium (an extra spot pointing away from the box): what is left of
   its cost is its Algorithm 1 pass (the light volume that shows it reaches nothing).

Each prints the seconds with and without (fastest of 3; the machine is shared) and the relative
RMSE between the two images. Usage: python benchmarks/render_shortcuts.py [--width 128]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

import mspsf  # noqa: F401
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import SpotLight
from mspsf.render.scenes import build_scene
from mspsf.scene import DensityGrid


def _timed(scene, settings, part="render"):
    best, result = float("inf"), None
    for repeat in range(3):
        r = Renderer(scene, dataclasses.replace(settings, seed=repeat))
        t = time.perf_counter()
        if part == "precompute":
            r.prepare_light(0)
            result = r
        else:
            result = r.render()
        best = min(best, time.perf_counter() - t)
    return best, result


def _rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2)))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--width", type=int, default=128)
    p.add_argument("--resolution", type=int, default=128)
    args = p.parse_args()
    settings = RenderSettings(resolution=args.resolution, spp=2)

    spot = build_scene("spot", args.width, args.width)
    marched = dataclasses.replace(spot, density=DensityGrid(np.ones((64, 64, 64))))
    t_closed, r_closed = _timed(spot, settings)
    t_march, r_march = _timed(marched, settings)
    print(
        f"1. homogeneous closed form: {t_closed:.2f} s vs marched {t_march:.2f} s (whole render, "
        f"{args.resolution}^3 light grid); image rel RMSE {_rmse(r_closed.total, r_march.total):.2e}"
    )

    room = build_scene("room", args.width, args.width)
    t_cut, r_cut = _timed(room, settings, "precompute")
    t_all, r_all = _timed(room, dataclasses.replace(settings, all_levels=True), "precompute")
    n_cut, n_all = (len(r.prepare_light(0).pyramid.levels) for r in (r_cut, r_all))
    img_cut = r_cut.render().total
    img_all = r_all.render().total
    print(
        f"2. pyramid levels needed ({n_cut}) vs all ({n_all}), room: Algorithm 1 {t_cut:.3f} s vs "
        f"{t_all:.3f} s; image rel RMSE {_rmse(img_cut, img_all):.2e}"
    )

    away = SpotLight((250.0, 250.0, 600.0), (250.0, 250.0, 2000.0), 1e5)
    two = dataclasses.replace(spot, lights=(*spot.lights, away))
    t_one, r_one = _timed(spot, settings)
    t_two, r_two = _timed(two, settings)
    print(
        f"3. extra light reaching no medium: {t_two:.2f} s vs {t_one:.2f} s without it "
        f"(skipped: {r_two.info['skipped_lights']}); image rel RMSE {_rmse(r_two.total, r_one.total):.2e}"
    )


if __name__ == "__main__":
    main()
