"""Model only what the scene requires: per scene, what each shortcut saves and how much it changes.

The renderer takes four shortcuts on its own (:mod:`mspsf.render.renderer`); each is measured here by
rendering once with it and once without it (same seed), timing the part it affects (fastest of
``repeats``) and comparing the images:

- ``closed form``: a homogeneous medium's column to the light is ``length * 1`` instead of a marched
  integral (without: the same medium as a density grid of ones, ``settings.resolution`` voxels per axis,
  so that the steps stay the same); the whole render is timed.
- ``pyramid cut``: only the pyramid levels up to the scene's largest blur width (without: all levels
  down to one voxel); Algorithm 1 is timed.
- ``light skip``: a light that reaches no medium gets no scattering pass (without:
  ``RenderSettings.light_skip = False``); the whole render is timed.
- ``multiple skip``: a light whose paths collect so few events that multiple scattering is negligible
  gets single scattering only (``RenderSettings.ms_skip``); the whole render is timed.

Image change: relative RMSE ``sqrt(mean (a - b)^2 / mean b^2)`` of the total images.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from mspsf.render.compare import image_metrics
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scene import RenderScene
from mspsf.scene import DensityGrid

__all__ = ["measure_shortcuts"]


def _fastest(run: Callable[[int], Any], repeats: int) -> tuple[float, Any]:
    best, result = float("inf"), None
    for repeat in range(repeats):
        t = time.perf_counter()
        result = run(repeat)
        best = min(best, time.perf_counter() - t)
    return best, result


def _change(a: np.ndarray, b: np.ndarray) -> float:
    change = image_metrics(a, b)["rel_rmse_raw"]
    if np.isnan(change):  # b is black
        return 0.0 if not np.any(a) else float("inf")
    return change


def _whole(scene: RenderScene, settings: RenderSettings, repeats: int) -> tuple[float, Any]:
    return _fastest(lambda _: Renderer(scene, settings).render(), repeats)


def measure_shortcuts(scene: RenderScene, settings: RenderSettings, repeats: int = 3) -> list[dict[str, Any]]:
    """One row per shortcut: whether the renderer takes it here, seconds with and without, image change."""
    rows = []
    t_with, base = _whole(scene, settings, repeats)

    def row(name: str, applies: bool, seconds_with: float, seconds_without: float, change: float) -> None:
        rows.append({"scene": scene.name, "shortcut": name, "applies": applies, "seconds with": seconds_with,
                     "seconds without": seconds_without, "image change": change})  # fmt: skip

    if scene.density is None:
        n = settings.resolution
        marched = dataclasses.replace(scene, density=DensityGrid(np.ones((n, n, n))))
        t_without, other = _whole(marched, settings, repeats)
        row("closed form", True, t_with, t_without, _change(base.total, other.total))
    else:
        row("closed form", False, t_with, t_with, 0.0)

    def precompute(all_levels: bool) -> Callable[[int], Renderer]:
        def run(_: int) -> Renderer:
            r = Renderer(scene, dataclasses.replace(settings, all_levels=all_levels))
            for index in range(len(scene.lights)):
                r.prepare_light(index)
            return r

        return run

    t_cut, r_cut = _fastest(precompute(False), repeats)
    t_all, r_all = _fastest(precompute(True), repeats)
    cut_levels = sum(len(r_cut.prepare_light(i).pyramid.levels) for i in range(len(scene.lights)))
    all_levels = sum(len(r_all.prepare_light(i).pyramid.levels) for i in range(len(scene.lights)))
    row("pyramid cut", cut_levels < all_levels, t_cut, t_all, _change(base.total, r_all.render().total))

    if base.info["skipped_lights"]:
        t_without, every = _whole(scene, dataclasses.replace(settings, light_skip=False), repeats)
        row("light skip", True, t_with, t_without, _change(base.total, every.total))
    else:
        row("light skip", False, t_with, t_with, 0.0)

    if base.info["multiple_skipped"]:
        t_without, forced = _whole(scene, dataclasses.replace(settings, ms_skip=0.0), repeats)
        row("multiple skip", True, t_with, t_without, _change(base.total, forced.total))
    else:
        row("multiple skip", False, t_with, t_with, 0.0)
    return rows
