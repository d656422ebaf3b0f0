"""The split's order on the report's scenes and the cubes at 64x64: the default (order from the medium)
beside delta-Eddington (order 2) and any other settings, against one same-seed reference per scene.

    .venv/bin/python studies/render_split_scenes.py [--scenes room,spot,cloud,plume,enclosure]
        [--cubes 2.25:0.8,5:0.85,20:0.85] [--spp 512 --batches 4 --seed 7] [--variants auto,order2]

Per scene: :func:`mspsf.render.mitsuba_ref.multiple_reference` (volpath full minus ``max_depth = 2``,
same seeds; cached as .npz under ``--cache``), the report's settings (density grid 32, light grid 64^3,
diffuse grid 32^3, 4 spp, ``ms_skip = 0``), the multiple scattering's mean relative bias with the
reference's standard error, and the seconds of the render. Variants: ``auto`` (the default),
``orderN`` (``split_order = N``), ``gridN`` (diffuse grid N^3), ``dirsN`` (N directions), ``resN``
(light grid N^3), joined with
``+`` (e.g. ``auto+grid64``). Lengths in mm.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import multiple_reference
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scenes import build_scene, homogeneous_cube

BASE = RenderSettings(resolution=64, diffuse_resolution=32, spp=4, ms_skip=0.0)


def variant(text: str) -> RenderSettings:
    """The settings a variant's text names (see the module docstring)."""
    settings = BASE
    for part in text.split("+"):
        names = (
            ("order", "split_order"),
            ("grid", "diffuse_resolution"),
            ("dirs", "directions"),
            ("res", "resolution"),
        )
        for prefix, name in names:
            if part.startswith(prefix):
                settings = dataclasses.replace(settings, **{name: int(part[len(prefix) :])})
                break
        else:
            if part != "auto":
                raise SystemExit(f"variant part {part!r}; valid: auto, orderN, gridN, dirsN, resN")
    return settings


def cached_reference(scene, spp: int, batches: int, seed: int, cache: Path) -> tuple[np.ndarray, np.ndarray]:
    """(mean, stderr) of :func:`multiple_reference`, cached by the scene's digest and the settings."""
    path = cache / f"ms_{scene.digest()[:16]}_{spp}_{batches}_{seed}.npz"
    if path.exists():
        z = np.load(path)
        return z["mean"], z["stderr"]
    ref = multiple_reference(scene, spp, batches, seed=seed)
    cache.mkdir(parents=True, exist_ok=True)
    np.savez(path, mean=ref.mean, stderr=ref.stderr)
    return ref.mean, ref.stderr


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", default="room,spot,cloud,plume,enclosure")
    p.add_argument("--cubes", default="2.25:0.8,5:0.85,20:0.85")
    p.add_argument("--width", type=int, default=64)
    p.add_argument("--spp", type=int, default=512)
    p.add_argument("--batches", type=int, default=4)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--variants", default="auto,order2")
    p.add_argument("--cache", type=Path, default=Path("store/render_studies"))
    a = p.parse_args()
    scenes = [build_scene(name, a.width, a.width, 32) for name in a.scenes.split(",") if name]
    for item in (c for c in a.cubes.split(",") if c):
        tau, g = (float(v) for v in item.split(":"))
        scenes.append(homogeneous_cube(tau, g, a.width))
    print(f"{a.width}x{a.width}; references {a.batches} x {a.spp} spp, seed {a.seed}", flush=True)
    for scene in scenes:
        mean, err = cached_reference(scene, a.spp, a.batches, a.seed, a.cache)
        row = []
        for text in a.variants.split(","):
            t = time.perf_counter()
            r = Renderer(scene, variant(text))
            result = r.render()
            seconds = time.perf_counter() - t
            m = image_metrics(result.multiple, mean, err)
            row.append(f"{text} (order {r.split_order}): {m['rel_bias']:+.3f}, {seconds:.1f} s")
        print(f"{scene.name}: " + "; ".join(row) + f" (+- {m['rel_bias_err']:.3f})", flush=True)


if __name__ == "__main__":
    main()
