"""Where an image's error lives: the whole-image squared error split by scattering order and by region.

With ``x = e + s + m`` the PSF image (emission, single, multiple), ``r`` volpath full and ``r2`` volpath
``max_depth = 2`` (single scattering and the light seen directly), the error per pixel is
``x - r = (e + s - r2) + (m - (r - r2))``: a single-scattering part and a multiple-scattering part.
Their squared sums, divided by ``sum r^2``, are the squares of the two parts' relative RMSE (the
cross term is what is left of the whole; reference noise is not subtracted here, it is reported as
``noise`` in the same units). ``multiple_part_level_matched`` is the multiple part with the PSF's
multiple scattering scaled to volpath's total: what is left of it is the error of the image's shape.

Regions, from the pixel-centre rays (numpy, nearest-voxel density, ``samples`` points per ray):

- ``outside``: the camera ray's optical depth through the medium ``c int rho ds`` below 0.1
  (outside the medium's silhouette);
- ``lit``: inside, and the optical depth to the light ``c col2`` at the ray's visible point (where the
  camera optical depth reaches ``min(1, tau / 2)``) below 1;
- ``deep``: inside, and that optical depth to the light at least 1.

Per region: its pixels, its share of the whole squared error and of the two parts', the multiple
scattering's bias there (``sum (m - r_ms) / sum r_ms`` over the region) and the region's share of
volpath's multiple scattering.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np
from scipy import ndimage

from mspsf.render.mitsuba_ref import reference
from mspsf.render.renderer import Renderer, RenderResult, RenderSettings
from mspsf.render.scene import RenderScene
from mspsf.render.scenes import SCENES, build_scene
from mspsf.render.side_by_side import light_mask

__all__ = ["REGIONS", "error_split", "pixel_regions"]

REGIONS = ("outside", "lit", "deep")


def _pixel_rays(scene: RenderScene) -> tuple[np.ndarray, np.ndarray]:
    cam = scene.camera
    py, px = np.mgrid[0 : cam.height, 0 : cam.width] + 0.5
    return np.asarray(cam.origin), cam.directions(px, py)


def pixel_regions(scene: RenderScene, column: np.ndarray, grid_h: float, samples: int = 512) -> np.ndarray:
    """Each pixel's region index into :data:`REGIONS` (H x W); ``column`` the light's column volume
    (mm) on cubic voxels of ``grid_h`` mm from ``box_min``."""
    o, d = _pixel_rays(scene)
    lo, hi = np.asarray(scene.box_min), np.asarray(scene.box_max)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_a, t_b = (lo - o) / d, (hi - o) / d
    t0 = np.clip(np.nanmax(np.minimum(t_a, t_b), axis=-1), 0.0, None)
    t1 = np.nanmin(np.maximum(t_a, t_b), axis=-1)
    t1 = np.maximum(t1, t0)
    u = (np.arange(samples) + 0.5) / samples
    ts = t0[..., None] + (t1 - t0)[..., None] * u
    x = o + d[..., None, :] * ts[..., None]
    rho = scene.density_array()
    cells = (x - lo) / (hi - lo) * np.array(rho.shape)
    idx = tuple(np.clip(cells[..., i].astype(int), 0, rho.shape[i] - 1) for i in range(3))
    c = scene.medium.absorption + scene.medium.scattering
    dtau = c * rho[idx] * ((t1 - t0) / samples)[..., None]
    tau = np.cumsum(dtau, axis=-1)
    total = tau[..., -1]
    visible = np.argmax(tau >= np.minimum(1.0, 0.5 * total)[..., None], axis=-1)
    xv = np.take_along_axis(x, visible[..., None, None], axis=-2)[..., 0, :]
    coords = [(xv[..., i] - lo[i]) / grid_h - 0.5 for i in range(3)]
    tau_light = c * ndimage.map_coordinates(column, coords, order=1, mode="nearest")
    region = np.where(tau_light < 1.0, 1, 2)
    return np.where(total < 0.1, 0, region)


def error_split(
    psf: RenderResult,
    full: np.ndarray,
    depth2: np.ndarray,
    regions: np.ndarray,
    noise: np.ndarray,
    mask: np.ndarray,
) -> dict[str, Any]:
    """The split (module docstring) of ``psf`` against volpath ``full`` and ``depth2`` (H x W) over the
    pixels where ``mask`` is true (:func:`mspsf.render.side_by_side.light_mask`); ``noise`` the per-pixel
    standard error of ``full`` (reported in the same units as ``whole``)."""
    ss_err = psf.emission + psf.single - depth2
    ms_ref = full - depth2
    ms_err = psf.multiple - ms_ref
    whole_err = ss_err + ms_err
    norm = float(np.sum(full[mask] ** 2))
    level = float(np.sum(ms_ref[mask]) / max(np.sum(psf.multiple[mask]), 1e-300))

    def rel(err: np.ndarray, where: np.ndarray) -> float:
        return float(np.sqrt(np.sum(err[where] ** 2) / norm))

    out: dict[str, Any] = {
        "whole": rel(whole_err, mask), "single_part": rel(ss_err, mask), "multiple_part": rel(ms_err, mask),
        "noise": rel(noise, mask), "ms_bias": float(np.sum(ms_err[mask]) / np.sum(ms_ref[mask])),
        "multiple_part_level_matched": rel(psf.multiple * level - ms_ref, mask),
        "regions": {},
    }  # fmt: skip
    for i, name in enumerate(REGIONS):
        where = mask & (regions == i)
        ref_ms = float(np.sum(ms_ref[where]))
        out["regions"][name] = {
            "pixels": int(where.sum()),
            "whole_share": rel(whole_err, where) ** 2 / out["whole"] ** 2,
            "single_share": rel(ss_err, where) ** 2 / max(out["single_part"] ** 2, 1e-300),
            "multiple_share": rel(ms_err, where) ** 2 / max(out["multiple_part"] ** 2, 1e-300),
            "ms_bias": float(np.sum(ms_err[where]) / ref_ms) if ref_ms > 0 else float("nan"),
            "ms_ref_share": ref_ms / float(np.sum(ms_ref[mask])),
        }
    return out


def main() -> None:
    """``python -m mspsf.render.error_split SCENE [--width W --grid G --spp N --ref-spp M]``: the split
    of the default reading against cached volpath references (4 batches), as JSON."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scene", choices=list(SCENES))
    p.add_argument("--width", type=int, default=64)
    p.add_argument("--grid", type=int, default=32)
    p.add_argument("--resolution", type=int, default=64)
    p.add_argument("--spp", type=int, default=4)
    p.add_argument("--ref-spp", type=int, default=512)
    a = p.parse_args()
    scene = build_scene(a.scene, a.width, a.width, a.grid)
    renderer = Renderer(scene, RenderSettings(resolution=a.resolution, spp=a.spp))
    psf = renderer.render()
    full = reference(scene, a.ref_spp, 4, max_depth=-1, seed=1)
    depth2 = reference(scene, a.ref_spp, 4, max_depth=2, seed=2)
    data = renderer.prepare_light(0)
    regions = pixel_regions(scene, data.column, data.grid.h)
    mask = light_mask(psf.emission, scene)
    print(json.dumps(error_split(psf, full.mean, depth2.mean, regions, full.stderr, mask), indent=1))


if __name__ == "__main__":
    main()
