"""The room under the thin rule: where its error is, measured on its own (docs/renderer.md, "The thin rule").

    .venv/bin/python studies/render_thin_room.py variants [--width 256 --grid 64 --spp 8 --ref-spp 512]
        [--variants auto,order5+dirs128,order2+dirs32]
    .venv/bin/python studies/render_thin_room.py noise [--seeds 8 --spp-list 4,16]
    .venv/bin/python studies/render_thin_room.py spheres [--radii 15,5,2 --scene haze --ref-spp 32768]

``variants``: the room's whole-image relative RMSE (reference noise subtracted) and multiple-scattering
bias (volpath full minus ``max_depth = 2``, independent seeds, errors in quadrature) against the cached
references of ``$MSPSF_STORE`` (those of ``mspsf render room --compare``), per variant of the settings
(``auto`` the default; ``random``, ``orderN``, ``dirsN``, ``gridN`` joined with ``+``). ``noise``: at
64x64 and the trade-off's fast setting (light grid 32^3, diffuse grid 16, step x2) the renderer's own
noise at each ``--spp-list`` spp with random and with stratified pixel samples side by side (``--seeds``
renders against one at 1024 spp, relative to the reference's norm; single and multiple scattering apart),
the RMSE against the 4 x 4096 spp reference and the seconds, then the fixed-step march's own part of the
single scattering's error (the same rays at the default step and at 0.25 mm: what equiangular or any other
sampling along the rays could remove). ``spheres``: the renderer's single scattering (256 spp) at 64x64
against volpath ``max_depth = 2`` (4 x ``--ref-spp`` spp, cached; 512 suits the room, the haze needs about
64 times more) with the reference's sphere light of the scene's point light at each radius (mm), the same
pixels masked, over all of them and over the brightest 1 % of the reference.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import reference
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scenes import build_scene
from mspsf.render.side_by_side import REFERENCE_RUNS, light_mask

NAMES = {"order": "split_order", "dirs": "directions", "grid": "diffuse_resolution"}


def _settings(text: str, spp: int) -> RenderSettings:
    """The settings a variant's text names (``auto``, ``random`` (the pixel samples unstratified),
    ``orderN``, ``dirsN``, ``gridN``, joined with +)."""
    values: dict[str, int | bool] = {}
    for part in text.split("+"):
        prefix = part.rstrip("0123456789")
        if part not in ("auto", "random") and (prefix not in NAMES or prefix == part):
            raise SystemExit(f"variant part {part!r}; valid: auto, random, orderN, dirsN, gridN")
        if part == "random":
            values["stratified"] = False
        elif part != "auto":
            values[NAMES[prefix]] = int(part[len(prefix) :])
    return RenderSettings(resolution=64, spp=spp, **values)


def variants(a: argparse.Namespace) -> None:
    scene = build_scene("room", a.width, a.width, a.grid)
    full, single = (reference(scene, a.ref_spp, 4, max_depth=d, seed=s) for d, s in REFERENCE_RUNS)
    ms, ms_err = full.mean - single.mean, np.sqrt(full.stderr**2 + single.stderr**2)
    for text in a.variants.split(","):
        r = Renderer(scene, _settings(text, a.spp))
        out = r.render()
        mask = light_mask(out.emission, scene)
        w = image_metrics(out.total, full.mean, full.stderr, mask)
        m = image_metrics(out.multiple, ms, ms_err, mask)
        print(f"{text} ({r.directions} directions, order {r.split_order}): whole RMSE {w['rel_rmse']:.3f} "
              f"(noise {w['ref_noise_rmse']:.3f}), bias {w['rel_bias']:+.3f}; multiple {m['rel_bias']:+.3f} "
              f"+- {m['rel_bias_err']:.3f} (volpath 4 x {a.ref_spp} spp)", flush=True)  # fmt: skip


def _own_noise(scene, settings: RenderSettings, big, ref, mask, seeds: int) -> dict[str, list[float]]:
    """Per seed: the render's own noise against ``big`` (total, single, multiple; relative to the
    reference's norm), its RMSE against ``ref`` and its seconds."""
    norm = float(np.sqrt(np.sum(ref.mean[mask] ** 2)))
    Renderer(scene, settings).render()  # compiles the kernels outside the timings
    rows: dict[str, list[float]] = {k: [] for k in ("total", "single", "multiple", "rmse", "seconds")}
    for seed in range(seeds):
        t = time.perf_counter()
        out = Renderer(scene, dataclasses.replace(settings, seed=seed)).render()
        rows["seconds"].append(time.perf_counter() - t)
        for k in ("total", "single", "multiple"):
            rows[k].append(float(np.sqrt(np.sum((getattr(out, k) - getattr(big, k))[mask] ** 2)) / norm))
        rows["rmse"].append(image_metrics(out.total, ref.mean, ref.stderr, mask)["rel_rmse"])
    return rows


def _spread(values: list[float]) -> str:
    v = np.asarray(values)
    return f"{v.mean():.4f} +- {v.std(ddof=1) / np.sqrt(v.size):.4f} ({v.min():.4f}-{v.max():.4f})"


def noise(a: argparse.Namespace) -> None:
    scene = build_scene("room", 64, 64, 32)
    ref = reference(scene, 4096, 4, max_depth=-1, seed=1)
    fast = RenderSettings(resolution=32, diffuse_resolution=16, spp=4, step_scale=2.0)
    big = Renderer(scene, dataclasses.replace(fast, spp=1024, seed=99)).render()
    mask = light_mask(big.emission, scene)
    m = image_metrics(big.total, ref.mean, ref.stderr, mask)
    print(f"1024 spp: whole RMSE {m['rel_rmse']:.4f}, bias {m['rel_bias']:+.4f} +- {m['rel_bias_err']:.4f} "
          f"(volpath 4 x 4096 spp, noise {m['ref_noise_rmse']:.4f})")  # fmt: skip
    for spp in (int(v) for v in a.spp_list.split(",")):
        for stratified in (False, True):
            settings = dataclasses.replace(fast, spp=spp, stratified=stratified)
            rows = _own_noise(scene, settings, big, ref, mask, a.seeds)
            print(f"{spp} spp, {'stratified' if stratified else 'random'} ({a.seeds} seeds: mean +- its "
                  f"error (range)): own noise {_spread(rows['total'])}, single {_spread(rows['single'])}, "
                  f"multiple {_spread(rows['multiple'])}; RMSE {_spread(rows['rmse'])}; seconds "
                  f"{min(rows['seconds']):.3f} (fastest; {min(rows['seconds']) / spp * 1e3:.1f} ms per spp)",
                  flush=True)  # fmt: skip
    single = dataclasses.replace(fast, multiple=False)
    norm, step = float(np.sqrt(np.sum(ref.mean[mask] ** 2))), Renderer(scene, single).step
    for seed in range(a.seeds):  # the same camera rays (seed), the step as above and 0.25 mm
        coarse = Renderer(scene, dataclasses.replace(single, seed=seed)).render().single
        fine = Renderer(scene, dataclasses.replace(single, seed=seed, step=0.25)).render().single
        print(
            f"seed {seed}, 4 spp: the march's own error (step {step:.3g} mm against "
            f"0.25 mm, the same rays) {np.sqrt(np.sum((coarse - fine)[mask] ** 2)) / norm:.4f}",
            flush=True,
        )


def spheres(a: argparse.Namespace) -> None:
    base = build_scene(a.scene, 64, 64, 32)
    settings = RenderSettings(resolution=64, spp=256, multiple=False, seed=5)
    mask = light_mask(Renderer(base, settings).render().emission, base)
    for radius in (float(v) for v in a.radii.split(",")):
        scene = dataclasses.replace(
            base, lights=(dataclasses.replace(base.lights[0], reference_radius=radius),)
        )
        start = time.perf_counter()
        d2 = reference(scene, a.ref_spp, 4, max_depth=2, seed=2)
        out = Renderer(scene, settings).render()
        used = mask & light_mask(out.emission, scene)
        bright = used & (d2.mean >= np.quantile(d2.mean[used], 0.99))
        for label, pixels in (("all pixels", used), ("brightest 1 %", bright)):
            m = image_metrics(out.emission + out.single, d2.mean, d2.stderr, pixels)
            print(f"{a.scene}, sphere {radius:g} mm, {label}: single scattering bias {m['rel_bias']:+.4f} +- "
                  f"{m['rel_bias_err']:.4f} (volpath max_depth = 2, 4 x {a.ref_spp} spp; "
                  f"{time.perf_counter() - start:.0f} s)", flush=True)  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("what", choices=["variants", "noise", "spheres"])
    p.add_argument("--width", type=int, default=256)
    p.add_argument("--grid", type=int, default=64)
    p.add_argument("--spp", type=int, default=8)
    p.add_argument("--ref-spp", type=int, default=512)
    p.add_argument("--variants", default="auto,order5+dirs128,order2+dirs32,order2+dirs48,order3+dirs64")
    p.add_argument("--seeds", type=int, default=8)
    p.add_argument("--spp-list", default="4,16", help="noise: the spp to measure at")
    p.add_argument("--radii", default="15,5,2")
    p.add_argument("--scene", choices=["room", "haze"], default="room", help="spheres: the scene")
    a = p.parse_args()
    {"variants": variants, "noise": noise, "spheres": spheres}[a.what](a)


if __name__ == "__main__":
    main()
