"""Side by side: the PSF render, the volpath reference, single scattering only, differences, metrics.

For one scene: the PSF image ``emission + single + multiple`` (:mod:`mspsf.render.renderer`), the
volpath reference with full depth, a second volpath reference with ``max_depth = 2`` (exactly
single scattering, plus the light seen directly), and from them

- ``whole``: PSF total vs volpath full;
- ``single``: PSF ``emission + single`` vs volpath ``max_depth = 2`` (should agree within noise);
- ``multiple``: PSF ``multiple`` vs volpath full minus volpath ``max_depth = 2`` (their errors add in
  quadrature: independent seeds);

each as relative RMSE with the reference noise subtracted in quadrature and mean relative bias
(:func:`mspsf.render.compare.image_metrics`). :func:`compare_readings` repeats ``whole`` and
``multiple`` for several readings of line 13's weight (:class:`mspsf.render.renderer.MSWeight`)
against the same references. Pixels that see a reference sphere light directly,
and their neighbours, are masked out of every metric (the light is a sphere in both renderers, but
its pixels are not what is being compared). Writes EXR images, PNG previews, the side-by-side
figure, the scattering orders (the paper's Fig. 10 layout) and ``metrics.json`` into the output folder.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import ndimage

from mspsf.render.compare import image_metrics, rmse_text
from mspsf.render.images import tonemap, write_exr, write_png
from mspsf.render.mitsuba_ref import Reference, reference, reference_path
from mspsf.render.renderer import MSWeight, RenderSettings, render
from mspsf.render.scene import PointLight, RenderScene

__all__ = ["compare_readings", "compare_scene", "light_mask", "sphere_footprint", "uncached_reference_spp"]


@dataclass
class _References:
    full: Reference
    single: Reference

    @property
    def multiple(self) -> np.ndarray:
        return self.full.mean - self.single.mean

    @property
    def multiple_err(self) -> np.ndarray:  # independent seeds: errors add in quadrature
        return np.sqrt(self.full.stderr**2 + self.single.stderr**2)


REFERENCE_RUNS = ((-1, 1), (2, 2))
"""(max_depth, seed) of the two volpath references: full depth, and single scattering (two events)."""


def _references(scene: RenderScene, ref_spp: int, ref_batches: int, cache: bool) -> _References:
    return _References(
        *(reference(scene, ref_spp, ref_batches, max_depth=d, seed=s, cache=cache) for d, s in REFERENCE_RUNS)
    )


def uncached_reference_spp(scene: RenderScene, ref_spp: int, ref_batches: int) -> int:
    """Volpath samples per pixel that :func:`compare_scene` will render for ``scene``: those of its
    references not in the cache."""
    return sum(
        ref_spp * ref_batches
        for depth, seed in REFERENCE_RUNS
        if not reference_path(scene, ref_spp, ref_batches, depth, seed).exists()
    )


def sphere_footprint(scene: RenderScene) -> np.ndarray:
    """The pixels (H x W, bool) whose area a reference sphere light covers in part or whole: those whose
    centre ray lies within the sphere's angular radius plus the pixel's own half-diagonal of it."""
    cam = scene.camera
    py, px = np.mgrid[0 : cam.height, 0 : cam.width]
    centres = cam.directions(px + 0.5, py + 0.5)
    half = np.zeros(centres.shape[:2])
    for corner_x in (0, 1):
        for corner_y in (0, 1):
            corner = cam.directions(px + corner_x, py + corner_y)
            half = np.maximum(half, np.arccos(np.clip(np.sum(corner * centres, axis=-1), -1.0, 1.0)))
    covered = np.zeros(half.shape, bool)
    for light in scene.lights:
        if not isinstance(light, PointLight) or light.reference_radius <= 0:
            continue
        to_light = np.subtract(light.position, cam.origin)
        distance = float(np.linalg.norm(to_light))
        radius = math.asin(min(1.0, light.reference_radius / distance))
        angle = np.arccos(np.clip(centres @ (to_light / distance), -1.0, 1.0))
        covered |= angle <= radius + half
    return covered


def light_mask(emission: np.ndarray, scene: RenderScene) -> np.ndarray:
    """The pixels used by the metrics: none that a reference sphere light covers (by geometry:
    :func:`sphere_footprint`), none where the PSF image ``emission`` sees one, nor their neighbours.

    The footprint keeps a sphere out that the render's few samples per pixel missed: the haze's 2 mm
    sphere at 64x64 covers about 9 % of one pixel, so 4 spp see it in about a third of the renders and
    volpath's 4096 always, and one such pixel gave the haze's image a relative RMSE of 4.4."""
    return ~(ndimage.binary_dilation(np.asarray(emission) > 0, iterations=1) | sphere_footprint(scene))


def compare_scene(
    scene: RenderScene,
    settings: RenderSettings,
    out: str | Path,
    ref_spp: int = 256,
    ref_batches: int = 4,
    cache: bool = True,
) -> dict[str, Any]:
    """Render ``scene`` both ways, write images and metrics to ``out``; return the metrics."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    psf = render(scene, settings)
    psf_seconds = time.perf_counter() - t
    refs = _references(scene, ref_spp, ref_batches, cache)
    full, single, ms_ref = refs.full, refs.single, refs.multiple
    mask = light_mask(psf.emission, scene)
    metrics = {
        "scene": scene.name,
        "pixels": [scene.camera.width, scene.camera.height],
        "masked_pixels": int((~mask).sum()),
        "psf_seconds": psf_seconds,
        "psf_timings": psf.timings,
        "psf_info": psf.info,
        "settings": dataclasses.asdict(settings),
        "reference": {
            "spp": ref_spp * ref_batches,
            "batches": ref_batches,
            "seconds_full": full.seconds,
            "seconds_depth2": single.seconds,
            "rr": "off",
        },
        "whole": image_metrics(psf.total, full.mean, full.stderr, mask),
        "single": image_metrics(psf.emission + psf.single, single.mean, single.stderr, mask),
        "multiple": image_metrics(psf.multiple, ms_ref, refs.multiple_err, mask),
        "single_only_vs_full": image_metrics(psf.emission + psf.single, full.mean, full.stderr, mask),
    }
    images = {
        "psf": psf.total,
        "psf_single": psf.emission + psf.single,
        "psf_multiple": psf.multiple,
        "volpath": full.mean,
        "volpath_depth2": single.mean,
        "volpath_multiple": ms_ref,
    }
    for name, img in images.items():
        write_exr(out / f"{name}.exr", img)
    exposure = 1.0 / max(float(np.percentile(full.mean[mask], 99.0)), 1e-30)
    for name, img in images.items():
        write_png(out / f"{name}.png", img, exposure)
    _figure(out / "side_by_side.png", images, exposure, metrics)
    orders = {"no scattering": psf.emission, "+ single": psf.emission + psf.single, "+ multiple": psf.total,
              "volpath": full.mean}  # fmt: skip
    _orders_figure(out / "scattering_orders.png", orders, exposure, scene.name)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, default=float))
    return metrics


def compare_readings(
    scene: RenderScene,
    settings: RenderSettings,
    readings: Sequence[MSWeight],
    ref_spp: int = 256,
    ref_batches: int = 4,
    cache: bool = True,
) -> list[dict[str, Any]]:
    """One row per reading of line 13: ``whole`` and ``multiple`` metrics against the same references
    (multiple scattering always computed: ``ms_skip = 0``, so that every reading is seen)."""
    refs = _references(scene, ref_spp, ref_batches, cache)
    rows = []
    for weight in readings:
        psf = render(scene, dataclasses.replace(settings, ms_weight=weight, ms_skip=0.0))
        mask = light_mask(psf.emission, scene)
        rows.append({
            "scene": scene.name,
            "reading": weight.label,
            "weight": dataclasses.asdict(weight),
            "whole": image_metrics(psf.total, refs.full.mean, refs.full.stderr, mask),
            "multiple": image_metrics(psf.multiple, refs.multiple, refs.multiple_err, mask),
        })  # fmt: skip
    return rows


def _orders_figure(path: Path, images: dict[str, np.ndarray], exposure: float, name: str) -> None:
    """The paper's Fig. 10 layout: no scattering, single, single + multiple (PSF), and volpath."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(images), figsize=(3.2 * len(images), 3.6))
    for ax, (title, img) in zip(axes, images.items(), strict=True):
        ax.imshow(tonemap(img, exposure), cmap="gray", vmin=0, vmax=255)
        ax.set_title(title, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"{name}: scattering orders (PSF renderer) and the volpath reference", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _figure(path: Path, images: dict[str, np.ndarray], exposure: float, metrics: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [
        ("PSF (single + multiple)", tonemap(images["psf"], exposure), "gray"),
        ("volpath reference", tonemap(images["volpath"], exposure), "gray"),
        ("single scattering only (PSF)", tonemap(images["psf_single"], exposure), "gray"),
        ("PSF - volpath", images["psf"] - images["volpath"], "RdBu_r"),
        ("multiple: PSF", images["psf_multiple"], "magma"),
        ("multiple: volpath full - depth 2", images["volpath_multiple"], "magma"),
    ]
    fig, axes = plt.subplots(2, 3, figsize=(11, 7.5))
    ms_top = max(
        float(np.percentile(images["volpath_multiple"], 99.5)),
        float(np.percentile(images["psf_multiple"], 99.5)),
        1e-30,
    )
    diff_top = max(float(np.percentile(np.abs(panels[3][1]), 99.0)), 1e-30)
    for ax, (title, img, cmap) in zip(axes.ravel(), panels, strict=True):
        if cmap == "gray":
            ax.imshow(img, cmap="gray", vmin=0, vmax=255)
        elif cmap == "RdBu_r":
            ax.imshow(img, cmap=cmap, vmin=-diff_top, vmax=diff_top)
        else:
            ax.imshow(img, cmap=cmap, vmin=0, vmax=ms_top)
        ax.set_title(title, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    w, m, s = metrics["whole"], metrics["multiple"], metrics["single"]
    fig.suptitle(
        f"{metrics['scene']}: whole rel. RMSE {rmse_text(w)}, bias {w['rel_bias']:+.3f}; "
        f"multiple RMSE {rmse_text(m)}, bias {m['rel_bias']:+.3f}; "
        f"single RMSE {rmse_text(s)}, bias {s['rel_bias']:+.3f}",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
