"""The same scenes as Mitsuba 3 scenes, rendered with ``volpath`` as references (cached on disk).

Translation of a :class:`~mspsf.render.scene.RenderScene`:

- the medium box is a ``cube`` with a ``null`` BSDF whose interior is a ``homogeneous`` medium
  (no density grid) or a ``heterogeneous`` one: ``sigma_t`` a ``gridvolume`` of the density with
  ``filter_type = "nearest"`` (the density grid's nearest-voxel convention) scaled by
  ``C_abs + C_sca``, ``albedo = C_sca / (C_abs + C_sca)``; phase ``hg`` or ``isotropic``;
- occluders are ``cube`` shapes with a black ``diffuse`` BSDF (reflectance 0);
- a point light with ``reference_radius > 0`` becomes a ``sphere`` with an ``area`` emitter of
  radiance ``I / (pi r^2)`` (same power; a point light inside a medium gives volpath infinite
  variance), radius 0 a ``point`` emitter; spot and directional lights map to ``spot`` and
  ``directional``;
- the camera is a ``perspective`` sensor (``fov_axis = "x"``, box pixel filter), inside the medium
  if its origin is inside the box.

``volpath`` runs without Russian roulette (``rr_depth`` = 10^6); ``max_depth = 2`` is exactly single
scattering. :func:`reference` renders ``batches`` independent seeds and returns the per-pixel mean
and its standard error, cached as ``.npz`` under ``$MSPSF_STORE/render`` (default ``store/render``).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mspsf.render.scene import DirectionalLight, PointLight, RenderScene, SpotLight
from mspsf.scene import HenyeyGreenstein

__all__ = ["Reference", "mitsuba_scene_dict", "multiple_reference", "reference", "reference_path"]

NO_ROULETTE = 1_000_000


def _mi() -> Any:
    import mitsuba as mi

    if mi.variant() is None:
        from mspsf.backend import backend_name

        mi.set_variant("cuda_ad_mono" if backend_name() == "cuda" else "llvm_ad_mono")
    return mi


def _inside(p: Any, lo: Any, hi: Any) -> bool:
    return all(a < x < b for x, a, b in zip(p, lo, hi, strict=True))


def _box_transform(mi: Any, lo: Any, hi: Any) -> Any:
    centre = [(a + b) / 2 for a, b in zip(lo, hi, strict=True)]
    half = [(b - a) / 2 for a, b in zip(lo, hi, strict=True)]
    return mi.ScalarTransform4f().translate(centre).scale(half)


def mitsuba_scene_dict(scene: RenderScene, max_depth: int = -1) -> dict[str, Any]:
    """A ``mi.load_dict`` dictionary of ``scene`` with a volpath integrator of ``max_depth``."""
    mi = _mi()
    med = scene.medium
    c = med.extinction
    albedo = med.scattering / c if c > 0 else 0.0
    phase = (
        {"type": "hg", "g": med.phase.g} if isinstance(med.phase, HenyeyGreenstein) else {"type": "isotropic"}
    )
    if scene.density is None:
        medium = {"type": "homogeneous", "sigma_t": c, "albedo": albedo, "phase": phase}
    else:
        grid = np.ascontiguousarray(scene.density.values.transpose(2, 1, 0), dtype=np.float32)
        lo, hi = scene.box_min, scene.box_max
        to_world = (
            mi.ScalarTransform4f().translate(list(lo)).scale([b - a for a, b in zip(lo, hi, strict=True)])
        )
        medium = {
            "type": "heterogeneous",
            "sigma_t": {
                "type": "gridvolume",
                "grid": mi.VolumeGrid(grid[..., None]),
                "filter_type": "nearest",
                "to_world": to_world,
            },
            "albedo": albedo,
            "scale": c,
            "phase": phase,
        }
    cam = scene.camera
    sensor: dict[str, Any] = {
        "type": "perspective",
        "fov": cam.fov,
        "fov_axis": "x",
        "to_world": mi.ScalarTransform4f().look_at(origin=cam.origin, target=cam.target, up=cam.up),
        "film": {
            "type": "hdrfilm",
            "width": cam.width,
            "height": cam.height,
            "rfilter": {"type": "box"},
            "pixel_format": "luminance",
        },
    }
    if _inside(cam.origin, scene.box_min, scene.box_max):
        sensor["medium"] = {"type": "ref", "id": "medium"}
    d: dict[str, Any] = {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": int(max_depth), "rr_depth": NO_ROULETTE},
        "medium": medium,
        "sensor": sensor,
        "box": {
            "type": "cube",
            "to_world": _box_transform(mi, scene.box_min, scene.box_max),
            "bsdf": {"type": "null"},
            "interior": {"type": "ref", "id": "medium"},
        },
    }
    black = {"type": "diffuse", "reflectance": {"type": "uniform", "value": 0.0}}
    for i, occ in enumerate(scene.occluders):
        shape: dict[str, Any] = {
            "type": "cube",
            "to_world": _box_transform(mi, occ.min, occ.max),
            "bsdf": black,
        }
        if _inside(occ.min, scene.box_min, scene.box_max) or _inside(occ.max, scene.box_min, scene.box_max):
            shape["exterior"] = {"type": "ref", "id": "medium"}
        d[f"occluder_{i}"] = shape
    for i, light in enumerate(scene.lights):
        if isinstance(light, PointLight) and light.reference_radius > 0:
            r = light.reference_radius
            shape = {
                "type": "sphere",
                "center": list(light.position),
                "radius": r,
                "bsdf": black,
                "emitter": {
                    "type": "area",
                    "radiance": {"type": "uniform", "value": light.intensity / (np.pi * r * r)},
                },
            }
            if _inside(light.position, scene.box_min, scene.box_max):
                shape["exterior"] = {"type": "ref", "id": "medium"}
            d[f"light_{i}"] = shape
        elif isinstance(light, PointLight):
            d[f"light_{i}"] = {
                "type": "point",
                "position": list(light.position),
                "intensity": {"type": "uniform", "value": light.intensity},
            }
        elif isinstance(light, SpotLight):
            d[f"light_{i}"] = {
                "type": "spot",
                "to_world": mi.ScalarTransform4f().look_at(
                    origin=light.position, target=light.target, up=_any_up(light.direction)
                ),
                "intensity": {"type": "uniform", "value": light.intensity},
                "cutoff_angle": light.cutoff_angle,
                "beam_width": light.beam_width,
            }
        elif isinstance(light, DirectionalLight):
            d[f"light_{i}"] = {
                "type": "directional",
                "direction": list(light.direction),
                "irradiance": {"type": "uniform", "value": light.irradiance},
            }
    return d


def _any_up(direction: Any) -> list[float]:
    return [1.0, 0.0, 0.0] if abs(direction[2]) > 0.9 else [0.0, 0.0, 1.0]


@dataclass
class Reference:
    """A volpath reference: per-pixel mean (H x W) and its standard error over ``batches`` seeds."""

    mean: np.ndarray
    stderr: np.ndarray
    spp: int
    batches: int
    max_depth: int
    seconds: float

    @classmethod
    def from_batches(cls, images: np.ndarray, spp: int, max_depth: int, seconds: float) -> Reference:
        """The mean and standard error over the first axis of ``images`` (batches x H x W)."""
        batches = len(images)
        stderr = images.std(axis=0, ddof=1) / np.sqrt(batches)
        return cls(images.mean(axis=0), stderr, spp, batches, max_depth, seconds)


def reference_cache() -> Path:
    """The folder of the cached volpath references: ``$MSPSF_STORE/render`` (default ``store/render``)."""
    return Path(os.environ.get("MSPSF_STORE", "store")) / "render"


def reference_path(scene: RenderScene, spp: int, batches: int, max_depth: int = -1, seed: int = 0) -> Path:
    """Where :func:`reference` caches the volpath reference of these settings (it may not exist yet)."""
    mi = _mi()
    key = json.dumps(
        {"scene": scene.digest(), "spp": spp, "batches": batches, "depth": max_depth, "seed": seed,
         "mitsuba": mi.__version__, "variant": mi.variant(), "v": 1},
        sort_keys=True,
    )  # fmt: skip
    return reference_cache() / f"ref_{hashlib.sha256(key.encode()).hexdigest()[:32]}.npz"


def reference(
    scene: RenderScene, spp: int, batches: int = 4, max_depth: int = -1, seed: int = 0, cache: bool = True
) -> Reference:
    """Render ``batches`` x ``spp`` samples per pixel with volpath; cached by scene and settings."""
    if spp < 1 or batches < 2:
        raise ValueError(f"spp = {spp}, batches = {batches}; valid: spp >= 1, batches >= 2 (for the error)")
    mi = _mi()
    path = reference_path(scene, spp, batches, max_depth, seed)
    if cache and path.exists():
        z = np.load(path)
        return Reference(z["mean"], z["stderr"], spp, batches, max_depth, float(z["seconds"]))
    t = time.perf_counter()
    mscene = mi.load_dict(mitsuba_scene_dict(scene, max_depth))
    images = []
    for b in range(batches):
        img = mi.render(mscene, spp=spp, seed=seed * 1000 + b)
        images.append(np.asarray(img, dtype=np.float64)[..., 0])
    result = Reference.from_batches(np.stack(images), spp, max_depth, time.perf_counter() - t)
    if cache:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, mean=result.mean, stderr=result.stderr, seconds=result.seconds)
        os.replace(tmp, path)
    return result


def multiple_reference(scene: RenderScene, spp: int, batches: int = 4, seed: int = 0) -> Reference:
    """Multiple scattering alone: volpath full minus volpath ``max_depth = 2`` rendered with the same
    seed per batch, so that both follow the same paths up to their second vertex and the difference is
    exactly the paths with two or more scattering events (checked: no pixel of any batch may come out
    negative beyond float32 rounding); mean and standard error over the batches' differences. Far less
    noisy than the difference of independent references; not cached."""
    if spp < 1 or batches < 2:
        raise ValueError(f"spp = {spp}, batches = {batches}; valid: spp >= 1, batches >= 2 (for the error)")
    mi = _mi()
    t = time.perf_counter()
    full, direct = (mi.load_dict(mitsuba_scene_dict(scene, depth)) for depth in (-1, 2))
    diffs = []
    for b in range(batches):
        a, c = (np.asarray(mi.render(s, spp=spp, seed=seed * 1000 + b), dtype=np.float64)[..., 0]
                for s in (full, direct))  # fmt: skip
        if np.any(a - c < -1e-5 * max(float(a.max()), 1e-30)):
            raise RuntimeError("volpath full and max_depth = 2 did not follow the same paths")
        diffs.append(a - c)
    return Reference.from_batches(np.stack(diffs), spp, -1, time.perf_counter() - t)
