"""The room under the thin rule: where its error is, measured on its own (docs/renderer.md, "The thin rule").

    .venv/bin/python studies/render_thin_room.py variants [--width 256 --grid 64 --spp 8 --ref-spp 512]
        [--variants auto,order5+dirs128,order2+dirs32]
    .venv/bin/python studies/render_thin_room.py noise [--seeds 8]
    .venv/bin/python studies/render_thin_room.py spheres [--radii 15,5,2]

``variants``: the room's whole-image relative RMSE (reference noise subtracted) and multiple-scattering
bias (volpath full minus ``max_depth = 2``, independent seeds, errors in quadrature) against the cached
references of ``$MSPSF_STORE`` (those of ``mspsf render room --compare``), per variant of the settings
(``auto`` the default; ``orderN``, ``dirsN``, ``gridN`` joined with ``+``). ``noise``: at 64x64 and the
trade-off's fast setting (light grid 32^3, diffuse grid 16, step x2, 4 spp) the renderer's own noise
(``--seeds`` renders against one at 256 spp, relative to the reference's norm; single and multiple
scattering apart) and its systematic error against the 4 x 4096 spp reference. ``spheres``: the
renderer's single scattering (256 spp) at 64x64 against volpath ``max_depth = 2`` (4 x 512 spp, cached)
with the reference's sphere light of the room's point light at each radius (mm), the same pixels masked.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import reference
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scenes import build_scene
from mspsf.render.side_by_side import REFERENCE_RUNS, light_mask

NAMES = {"order": "split_order", "dirs": "directions", "grid": "diffuse_resolution"}


def _settings(text: str, spp: int) -> RenderSettings:
    """The settings a variant's text names (``auto``, ``orderN``, ``dirsN``, ``gridN``, joined with +)."""
    values: dict[str, int] = {}
    for part in text.split("+"):
        prefix = part.rstrip("0123456789")
        if part != "auto" and (prefix not in NAMES or prefix == part):
            raise SystemExit(f"variant part {part!r}; valid: auto, orderN, dirsN, gridN")
        if part != "auto":
            values[NAMES[prefix]] = int(part[len(prefix) :])
    return RenderSettings(resolution=64, spp=spp, **values)


def variants(a: argparse.Namespace) -> None:
    scene = build_scene("room", a.width, a.width, a.grid)
    full, single = (reference(scene, a.ref_spp, 4, max_depth=d, seed=s) for d, s in REFERENCE_RUNS)
    ms, ms_err = full.mean - single.mean, np.sqrt(full.stderr**2 + single.stderr**2)
    for text in a.variants.split(","):
        r = Renderer(scene, _settings(text, a.spp))
        out = r.render()
        mask = light_mask(out.emission)
        w = image_metrics(out.total, full.mean, full.stderr, mask)
        m = image_metrics(out.multiple, ms, ms_err, mask)
        print(f"{text} ({r.directions} directions, order {r.split_order}): whole RMSE {w['rel_rmse']:.3f} "
              f"(noise {w['ref_noise_rmse']:.3f}), bias {w['rel_bias']:+.3f}; multiple {m['rel_bias']:+.3f} "
              f"+- {m['rel_bias_err']:.3f} (volpath 4 x {a.ref_spp} spp)", flush=True)  # fmt: skip


def noise(a: argparse.Namespace) -> None:
    scene = build_scene("room", 64, 64, 32)
    ref = reference(scene, 4096, 4, max_depth=-1, seed=1)
    fast = RenderSettings(resolution=32, diffuse_resolution=16, spp=4, step_scale=2.0)
    big = Renderer(scene, dataclasses.replace(fast, spp=256, seed=99)).render()
    mask = light_mask(big.emission)
    norm = float(np.sqrt(np.sum(ref.mean[mask] ** 2)))
    m = image_metrics(big.total, ref.mean, ref.stderr, mask)
    print(f"256 spp: whole RMSE {m['rel_rmse']:.4f}, bias {m['rel_bias']:+.4f} (volpath 4 x 4096 spp)")
    for seed in range(a.seeds):
        out = Renderer(scene, dataclasses.replace(fast, seed=seed)).render()
        parts = {k: np.sqrt(np.sum((getattr(out, k) - getattr(big, k))[mask] ** 2)) / norm
                 for k in ("total", "single", "multiple")}  # fmt: skip
        m = image_metrics(out.total, ref.mean, ref.stderr, mask)
        print(f"seed {seed}, 4 spp: RMSE {m['rel_rmse']:.4f}; own noise {parts['total']:.4f} (single "
              f"{parts['single']:.4f}, multiple {parts['multiple']:.4f})", flush=True)  # fmt: skip


def spheres(a: argparse.Namespace) -> None:
    base = build_scene("room", 64, 64, 32)
    settings = RenderSettings(resolution=64, spp=256, multiple=False, seed=5)
    mask = light_mask(Renderer(base, settings).render().emission)
    for radius in (float(v) for v in a.radii.split(",")):
        scene = dataclasses.replace(
            base, lights=(dataclasses.replace(base.lights[0], reference_radius=radius),)
        )
        d2 = reference(scene, 512, 4, max_depth=2, seed=2)
        out = Renderer(scene, settings).render()
        m = image_metrics(out.emission + out.single, d2.mean, d2.stderr, mask & light_mask(out.emission))
        print(f"sphere {radius:g} mm: single scattering bias {m['rel_bias']:+.4f} +- {m['rel_bias_err']:.4f} "
              "(volpath max_depth = 2, 4 x 512 spp)", flush=True)  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=["variants", "noise", "spheres"])
    p.add_argument("--width", type=int, default=256)
    p.add_argument("--grid", type=int, default=64)
    p.add_argument("--spp", type=int, default=8)
    p.add_argument("--ref-spp", type=int, default=512)
    p.add_argument("--variants", default="auto,order5+dirs128,order2+dirs32,order2+dirs48,order3+dirs64")
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--radii", default="15,5,2")
    a = p.parse_args()
    {"variants": variants, "noise": noise, "spheres": spheres}[a.what](a)


if __name__ == "__main__":
    main()
