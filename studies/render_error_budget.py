"""The renderer's error budget: each source of the ordinates default's error measured on its own.

    .venv/bin/python studies/render_error_budget.py [--parts split,directions,grid,point,beam]
        [--cases thin,dense,tau 2.25,tau 5] [--batches 16]

On the tests' scenes (``studies/render_bias_seeds.py``'s CASES: the thin box, the plume at 16x16, the
cubes of optical depth 2.25 and 5; 16x16 pixels) and at the tests' settings (32^3 light and diffuse
grids, 64 directions, 32 spp):

- ``split``: the delta-Eddington split itself, by volpath. With the phase ``f delta + (1 - f) HG_{g'}``
  the transport is that of the medium with scattering ``b (1 - f)`` and HG ``g'`` (a delta event
  changes nothing): volpath renders it exactly. Its multiple scattering is that total minus its single
  scattering, which is volpath ``max_depth = 2`` of the medium with extinction ``c``, scattering
  ``b (1 - f)`` and HG ``g'``. Per batch (same seed for all four renders) the split's multiple
  scattering minus HG's (full minus ``max_depth = 2``), over HG's (``multiple_reference``): how much
  the split alone moves the multiple scattering, mean and standard error over the batches.
  The renderer differs from the split phase in one place: it scores its forward part (light that has
  had delta events only, on the light leg) with the exact HG at its one other event instead of
  ``(1 - f) HG_{g'}``. For a directional light (the cubes) that adds the renderer's forward term (the
  default without the diffuse field's march) times ``1 - 1 / ratio`` per pixel, ``ratio`` the two
  phases' ratio at the central ray's angle: the split in the renderer's form.
- ``directions``: the default's multiple-scattering bias against ``multiple_reference`` at 64, 128 and
  256 directions (the ray effects and the phase matrix's resolution).
- ``grid``: the same at light / diffuse grids of 32 / 16, 32 / 32, 64 / 32 and 64 / 64 voxels along the
  longest side (the diffuse grid is at most the light grid; 64^3 at 64 directions).
- ``point``: the ray effects in vacuum: one isotropic source voxel, the fluence on the shell of voxels
  6 voxels away against ``Q / (4 pi r^2)``, mean and relative spread of the ratio over the shell.
- ``beam``: the sweeps' numerical diffusion in vacuum: one voxel emitting along one ordinate direction
  (the one nearest ``(0.8, 0.5, 0.33)``), its transverse standard deviation (voxels) 4, 8 and 16 planes
  downstream, where the exact beam keeps the source voxel's (0.29 voxels, a uniform voxel's).

References are rendered fresh with the seed of ``--seed`` (``$MSPSF_STORE`` not used).
"""

from __future__ import annotations

import argparse
import dataclasses
from unittest import mock

import numpy as np
from render_bias_seeds import CASES

import mspsf.render.renderer as renderer_module
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import _mi, mitsuba_scene_dict, multiple_reference
from mspsf.render.ordinates import Sweeps, directions, solve_ordinates, split_phase
from mspsf.render.renderer import RenderSettings, render
from mspsf.render.scene import DirectionalLight, RenderScene
from mspsf.scene import HenyeyGreenstein, Medium

PARTS = ("split", "directions", "grid", "point", "beam")


def _split_share(
    scene: RenderScene, multiple: float, spp: int, batches: int, seed: int
) -> tuple[float, float]:
    """Over batches, (mean, standard error) of the split phase's multiple scattering minus HG's, over
    ``multiple`` (HG's, the reference's sum)."""
    mi = _mi()
    med = scene.medium
    f, g_rest = split_phase(med.phase.mean_cosine)
    rest = HenyeyGreenstein(g_rest)
    split = dataclasses.replace(scene, medium=Medium(med.absorption, med.scattering * (1.0 - f), rest))
    once = dataclasses.replace(scene, medium=Medium(med.absorption + med.scattering * f,
                                                    med.scattering * (1.0 - f), rest))  # fmt: skip
    renders = [
        mi.load_dict(mitsuba_scene_dict(s, d)) for s, d in ((split, -1), (once, 2), (scene, -1), (scene, 2))
    ]
    diffs = []
    for b in range(batches):
        total, single, hg, hg_single = (
            float(np.sum(np.asarray(mi.render(r, spp=spp, seed=seed * 1000 + b), np.float64)[..., 0]))
            for r in renders
        )
        diffs.append((total - single) - (hg - hg_single))
    d = np.array(diffs) / multiple
    return float(d.mean()), float(d.std(ddof=1) / np.sqrt(batches))


def _forward_correction(scene: RenderScene, multiple: float) -> float | None:
    """What the renderer's HG at the forward part's event adds to the split phase's multiple scattering,
    over ``multiple``: its forward term (the default without the diffuse field's march) times ``1 - 1 /
    ratio`` per pixel (:func:`_last_event_ratio`); None unless the scene's one light is directional."""
    f, g_rest = split_phase(scene.medium.phase.mean_cosine)
    ratio = _last_event_ratio(scene, f, g_rest)
    if ratio is None:
        return None
    with mock.patch.object(renderer_module, "march_field", lambda *_args: 0.0):
        forward = render(scene, RenderSettings(resolution=32, spp=32, ms_skip=0.0)).multiple
    return float(np.sum(forward * (1.0 - 1.0 / ratio)) / multiple)


def _last_event_ratio(scene: RenderScene, f: float, g_rest: float) -> np.ndarray | None:
    """Per pixel, ``HG_g(theta) / ((1 - f) HG_{g'}(theta))`` at the angle between a directional light's
    direction of travel and the direction to the camera along the pixel's central ray (None for a scene
    whose one light is not directional)."""
    if len(scene.lights) != 1 or not isinstance(scene.lights[0], DirectionalLight):
        return None
    cam = scene.camera
    right, up, forward = cam.frame()
    tx = np.tan(np.radians(cam.fov) / 2)
    sx = (2.0 * (np.arange(cam.width) + 0.5) / cam.width - 1.0) * tx
    sy = (1.0 - 2.0 * (np.arange(cam.height) + 0.5) / cam.height) * tx * cam.height / cam.width
    d = forward + right * sx[None, :, None] + up * sy[:, None, None]
    mu = -(d / np.linalg.norm(d, axis=-1, keepdims=True)) @ np.asarray(scene.lights[0].direction)
    g = scene.medium.phase.mean_cosine
    return HenyeyGreenstein(g).pdf(mu) / ((1.0 - f) * HenyeyGreenstein(g_rest).pdf(mu))


def _bias(scene: RenderScene, ref, **settings) -> str:
    psf = render(scene, RenderSettings(**{"resolution": 32, "spp": 32, "ms_skip": 0.0, **settings}))
    m = image_metrics(psf.multiple, ref.mean, ref.stderr)
    return f"{m['rel_bias']:+.3f} +- {m['rel_bias_err']:.3f}"


def _point(n: int, size: int = 17, r: float = 6.0) -> tuple[float, float]:
    """(mean, relative standard deviation) of the fluence times ``4 pi r^2`` over the voxels whose centres
    are within half a voxel of the distance ``r`` from one isotropic source voxel of unit power."""
    shape = (size, size, size)
    q = np.zeros(shape)
    centre = size // 2
    q[centre, centre, centre] = 1.0
    zero = np.zeros(shape)
    light = np.zeros((3, *shape))
    light[2] = 1.0
    phi = solve_ordinates(q, light, zero, zero, 0.0, 1.0, n=n).fluence
    x = np.arange(size) - centre
    dist = np.sqrt(sum(a**2 for a in np.meshgrid(x, x, x, indexing="ij")))
    shell = np.abs(dist - r) <= 0.5
    ratio = phi[shell] * 4 * np.pi * dist[shell] ** 2
    return float(ratio.mean()), float(ratio.std() / ratio.mean())


def _beam(n: int, size: int = 24) -> list[float]:
    """The transverse standard deviation (voxels) of a one-voxel beam 4, 8 and 16 planes downstream."""
    dirs = directions(n)
    j = int(np.argmax(dirs @ (np.array([0.8, 0.5, 0.33]) / np.linalg.norm([0.8, 0.5, 0.33]))))
    shape = (size, size, size)
    src = np.zeros((n, *shape))
    src[j, 1, 1, 1] = 1.0
    rad = Sweeps(np.zeros(shape), dirs, 1.0)(src)[j]
    w = dirs[j]
    out = []
    for d in (4, 8, 16):
        plane = rad[1 + d]
        y, z = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
        centre = 1 + d * w[1:] / w[0]
        var = np.sum(plane * ((y - centre[0]) ** 2 + (z - centre[1]) ** 2)) / np.sum(plane) / 2
        out.append(float(np.sqrt(var)))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--parts", default=",".join(PARTS), help=f"comma-separated of {', '.join(PARTS)}")
    p.add_argument("--cases", default=",".join(CASES), help=f"comma-separated of {', '.join(CASES)}")
    p.add_argument("--batches", type=int, default=16, help="volpath batches for the split (default 16)")
    p.add_argument("--seed", type=int, default=3, help="volpath seed (default 3, the tests')")
    args = p.parse_args()
    parts, cases = args.parts.split(","), args.cases.split(",")
    if unknown := [x for x in parts if x not in PARTS] + [c for c in cases if c not in CASES]:
        p.error(f"{','.join(unknown)}; valid parts: {', '.join(PARTS)}; cases: {', '.join(CASES)}")
    for n in (64, 128, 256):
        if "point" in parts:
            mean, spread = _point(n)
            print(
                f"point source in vacuum, {n} directions: fluence / exact, shell 6 voxels away {mean:.3f}, "
                f"relative spread {spread:.3f}"
            )
        if "beam" in parts:
            sd = ", ".join(f"{x:.2f}" for x in _beam(n))
            print(f"beam in vacuum, {n} directions: sd at 4/8/16 planes {sd} voxels (exact 0.29)")
    for name in cases if {"split", "directions", "grid"} & set(parts) else []:
        make, spp, batches = CASES[name]
        ref = multiple_reference(make(), spp, batches, seed=args.seed)
        head = f"{name} (volpath {batches} x {spp} spp)"
        if "split" in parts:
            share, err = _split_share(make(), float(ref.mean.sum()), spp, args.batches, args.seed)
            text = f"{head}: split phase - HG = {share:+.3f} +- {err:.3f} of the multiple scattering"
            if (extra := _forward_correction(make(), float(ref.mean.sum()))) is not None:
                text += (
                    f"; the renderer's form (its forward part's event HG: {extra:+.3f}) {share + extra:+.3f}"
                )
            print(text, flush=True)
        if "directions" in parts:
            rows = [f"{n}: {_bias(make(), ref, directions=n)}" for n in (64, 128, 256)]
            print(f"{head}: bias by directions {'; '.join(rows)}", flush=True)
        if "grid" in parts:
            grids = ((32, 16), (32, 32), (64, 32), (64, 64))  # the diffuse grid is at most the light grid
            rows = [f"{a}/{d}: {_bias(make(), ref, resolution=a, diffuse_resolution=d)}" for a, d in grids]
            print(f"{head}: bias by light / diffuse grid {'; '.join(rows)}", flush=True)


if __name__ == "__main__":
    main()
