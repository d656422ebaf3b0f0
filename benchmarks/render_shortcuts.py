"""Model only what the scene requires: per scene, the time each shortcut saves and the image change.

Prints, for every procedural scene, each shortcut of :mod:`mspsf.render.shortcuts` (whether the
renderer takes it there, seconds with and without it, fastest of 3, their ratio, and the relative RMSE
between the two images). Usage: python benchmarks/render_shortcuts.py [--width 128] [--resolution 128]
"""

from __future__ import annotations

import argparse

import mspsf  # noqa: F401
from mspsf.render.renderer import RenderSettings
from mspsf.render.scenes import SCENES, build_scene
from mspsf.render.shortcuts import measure_shortcuts


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--width", type=int, default=128)
    p.add_argument("--resolution", type=int, default=128)
    p.add_argument("--grid", type=int, default=64)
    args = p.parse_args()
    settings = RenderSettings(resolution=args.resolution, spp=2)
    for name in SCENES:
        for row in measure_shortcuts(build_scene(name, args.width, args.width, args.grid), settings):
            if not row["applies"]:
                print(f"{name:9s} {row['shortcut']:13s} not taken")
                continue
            ratio = row["seconds without"] / row["seconds with"]
            print(
                f"{name:9s} {row['shortcut']:13s} {row['seconds with']:.3f} s vs "
                f"{row['seconds without']:.3f} s without ({ratio:.2f}x); "
                f"image rel RMSE {row['image change']:.2e}",
                flush=True,
            )


if __name__ == "__main__":
    main()
