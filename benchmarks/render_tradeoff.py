"""The trade, measured: relative RMSE vs seconds for volpath at rising spp, the PSF renderer at several
step scales, light-volume and diffusion-grid resolutions and samples per pixel (``--spp 4,16``), and
single scattering alone, against one
high-spp volpath reference per scene (cached; the same as `mspsf render-report`'s with the same
arguments; ``--ref-spp 512,spot:4096`` gives a scene its own spp per batch).
The PSF setting reported is the one with the largest measured speed-up (below) among those whose
error is resolved, timed again on its own with other seeds, so that the choice does not pick a lucky
timing.

Errors are relative RMSE over the image (pixels that see a light sphere masked out) with the
reference's own noise subtracted in quadrature.
Volpath's error is fitted as ``A / sqrt(seconds)`` (its Monte Carlo rate) and the speed-up at equal
error is ``(A / err_psf)^2 / seconds_psf``; where the PSF error is outside the range of volpath's
measured errors (1 to 1024 spp, and on up to 16384 while volpath is still worse than the PSF) the
speed-up extrapolates the fit and is flagged as such. Beside the fit, the speed-up where volpath's
measured curve first reaches the PSF error (log-log interpolation between runs) is printed, and the
measured lower bound: volpath's slowest run whose error is resolved and above the PSF's, over the PSF's
time. Where no PSF setting's error is resolved (it is below the reference noise), the setting with the
largest such lower bound is reported, against the noise it is below, as a lower bound only: no crossing
and no fit. The reference's own noise (relative RMSE) is printed: errors well below it are not resolved.
Times on this machine, one process; ratios are what matters.

Writes tradeoff.png and tradeoff.json into --out and, when ``mspsf render-report`` has written its
report there, redraws that report with the figure.

``--bound FACTOR`` measures a lower bound instead of the curve, for images where volpath's curve costs
too much (256x256): the PSF renderer's default settings only (light grid 64^3, diffuse grid 32, step x1,
``--spp``), then volpath at the spp that a 64 spp timing says takes FACTOR times the PSF's seconds (run
again at the rate that run measured while it took less and its error is above the PSF's). If the last
run's error is still above the PSF's, the speed-up is more than its seconds over the PSF's (measured);
if not, volpath is run again at half the spp until its error is above the PSF's, and the speed-up is
where the measured runs cross. Writes tradeoff_bound_WIDTH.json.

``--sphere MM`` gives the scenes' point lights a reference sphere of that radius (the room's is 15 mm)
instead of the scene's: a different scene, whose volpath references are rendered and cached anew.

Usage: python benchmarks/render_tradeoff.py [--scenes room,haze,spot,cloud,plume,enclosure] [--width 64]
    [--ref-spp 512,spot:4096] [--out reports/render] [--spp 4[,16]] [--sphere MM]
    python benchmarks/render_tradeoff.py --width 256 --grid 64 --spp 8 --bound 60
    [--ref-spp 512,spot:4096,cloud:128]
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import time
from pathlib import Path

import numpy as np

import mspsf  # noqa: F401
from mspsf.render.compare import image_metrics, rmse_text
from mspsf.render.mitsuba_ref import _mi, mitsuba_scene_dict, reference
from mspsf.render.renderer import Renderer, RenderSettings
from mspsf.render.scenes import SCENES, build_scene
from mspsf.render.side_by_side import light_mask
from mspsf.reports.render_report import write_render_report

MAX_SPP = 16384
"""Volpath's curve goes past 1024 spp, up to this, only while it has not reached the PSF's error."""


def _volpath_curve(scene, ref, mask, until: float, seed=1000):
    """Volpath's error and time at 1, 2, 4, ... 1024 spp, then doubling up to MAX_SPP while its error
    is still above ``until`` (the PSF's smallest resolved error), so that the curve reaches it."""
    mi = _mi()
    mscene = mi.load_dict(mitsuba_scene_dict(scene, -1))
    mi.render(mscene, spp=1, seed=seed - 1)  # compile once outside the timings
    rows = []
    spp = 1
    while spp <= 1024 or (spp <= MAX_SPP and _upper_error(rows[-1]) > until):
        t = time.perf_counter()
        img = np.asarray(mi.render(mscene, spp=spp, seed=seed + spp), dtype=np.float64)[..., 0]
        seconds = time.perf_counter() - t
        rows.append({"spp": spp, "seconds": seconds, **image_metrics(img, ref.mean, ref.stderr, mask)})
        spp *= 2
    return rows


def _upper_error(row: dict) -> float:
    """A run's relative RMSE, or where it is unresolved the reference noise it is below."""
    return float(row["rel_rmse"] if row["rel_rmse_resolved"] else row["rel_rmse_bound"])


def _first_crossing(vol: list[dict], error: float) -> float | None:
    """Seconds at which volpath's measured curve first reaches ``error`` (log-log interpolation between
    the two runs around it; a run whose error is unresolved counts as its reference-noise bound; None if
    no run reaches it)."""
    for before, after in zip([None, *vol[:-1]], vol, strict=True):
        if _upper_error(after) > error:
            continue
        if before is None or _upper_error(before) <= error:
            return float(after["seconds"])
        high, low = _upper_error(before), max(_upper_error(after), 1e-12)
        f = np.log(high / error) / np.log(high / low)
        return float(np.exp(np.log(before["seconds"]) + f * np.log(after["seconds"] / before["seconds"])))
    return None


def _measured_lower_bound(vol: list[dict], best: dict) -> float:
    """Volpath's slowest run whose resolved error is still above the PSF's (for an unresolved PSF error,
    above the reference noise it is below), over the PSF's time: a measured lower bound on the speed-up
    at equal error (0 when even volpath's fastest run is as good)."""
    slower = [v["seconds"] for v in vol if v["rel_rmse"] > _upper_error(best)]
    return max(slower, default=0.0) / best["seconds"]


def _measured_speedup(vol: list[dict], point: dict) -> float:
    """The measured speed-up of one PSF setting: at volpath's measured crossing of its error, else (no
    crossing, or the PSF's error unresolved) the measured lower bound (:func:`_measured_lower_bound`)."""
    crossing = _first_crossing(vol, point["rel_rmse"]) if point["rel_rmse_resolved"] else None
    return crossing / point["seconds"] if crossing is not None else _measured_lower_bound(vol, point)


def _scene(name: str, args: argparse.Namespace):
    """Scene ``name`` at the benchmark's size; with ``--sphere`` its point lights' reference spheres of
    that radius (mm) instead of the scene's."""
    scene = build_scene(name, args.width, args.width, args.grid)
    if args.sphere is None:
        return scene
    spheres = [getattr(light, "reference_radius", 0) > 0 for light in scene.lights]
    lights = tuple(
        dataclasses.replace(lt, reference_radius=args.sphere) if sphere else lt
        for lt, sphere in zip(scene.lights, spheres, strict=True)
    )
    return dataclasses.replace(scene, lights=lights)


def _sphere_mask(scene) -> np.ndarray:
    """The pixels scored (as in ``mspsf render-report``: those seeing a light sphere, and their
    neighbours, out), from a 4 spp probe with the random positions that every trade-off run before the
    stratified pixel samples used: the mask does not change with the renderer's sampling (stratified,
    the room's 64x64 probe masks 12 pixels instead of 14, and the two it lets in, the brightest next to
    the sphere, raise the 16 spp PSF's error from 0.043 to 0.045; docs/renderer.md)."""
    probe = RenderSettings(resolution=16, spp=4, multiple=False, stratified=False)
    return light_mask(Renderer(scene, probe).render().emission, scene)


def _reference_spp(text: str, name: str) -> int:
    """The spp per batch of ``name``'s reference from ``--ref-spp`` ("512" or "512,spot:4096")."""
    items = [item.split(":") for item in text.split(",") if item]
    default = [int(item[0]) for item in items if len(item) == 1]
    named = {item[0]: int(item[1]) for item in items if len(item) == 2}
    if len(default) != 1 or len(items) != 1 + len(named):
        raise SystemExit(f"--ref-spp {text!r}; valid: one spp, then scene:spp items (512,spot:4096)")
    return named.get(name, default[0])


def _spp_list(text: str) -> list[int]:
    """The PSF renderer's samples per pixel from ``--spp`` ("4" or "4,16": each swept with the grids and
    steps)."""
    spps = [int(item) for item in text.split(",") if item]
    if not spps or min(spps) < 1:
        raise SystemExit(f"--spp {text!r}; valid: one or more positive spp, comma-separated (4,16)")
    return spps


def _psf_point(scene, ref, settings, mask, part="total"):
    r = Renderer(scene, settings)
    r.render()  # warm-up: Dr.Jit compiles the kernels once per process
    seconds = float("inf")
    for repeat in range(3):  # the fastest of three: the machine is shared
        r = Renderer(scene, RenderSettings(**{**settings.__dict__, "seed": settings.seed + 1 + repeat}))
        t = time.perf_counter()
        res = r.render()
        seconds = min(seconds, time.perf_counter() - t)
    img = res.total if part == "total" else res.emission + res.single
    return {"seconds": seconds, **image_metrics(img, ref.mean, ref.stderr, mask)}


def _volpath_run(mi, mscene, spp: int, seed: int, ref, mask) -> dict:
    """One volpath render at ``spp``: its seconds and its error against ``ref``."""
    t = time.perf_counter()
    img = np.asarray(mi.render(mscene, spp=spp, seed=seed), dtype=np.float64)[..., 0]
    seconds = time.perf_counter() - t
    return {"spp": spp, "seconds": seconds, **image_metrics(img, ref.mean, ref.stderr, mask)}


def _bound_scene(scene, ref, mask, settings: RenderSettings, factor: float, seed: int = 1000) -> dict:
    """The PSF renderer at ``settings`` against volpath at the spp a 64 spp timing says takes ``factor``
    times as long (and at half the spp, again and again, while volpath's error is not above the PSF's):
    the measured lower bound, or the measured crossing (see the module docstring)."""
    psf = _psf_point(scene, ref, settings, mask)
    mi = _mi()
    mscene = mi.load_dict(mitsuba_scene_dict(scene, -1))
    mi.render(mscene, spp=1, seed=seed - 1)  # compile once outside the timings
    target = factor * psf["seconds"]
    probe = _volpath_run(mi, mscene, 64, seed - 2, ref, mask)
    spp = 16 * max(1, math.ceil(4 * target / probe["seconds"]))  # 64 spp took the probe's time
    vol = [_volpath_run(mi, mscene, spp, seed + spp, ref, mask)]
    while vol[-1]["seconds"] < target and _upper_error(vol[-1]) > _upper_error(psf):
        spp = 16 * math.ceil(1.1 * spp * target / vol[-1]["seconds"] / 16)  # at the rate it measured
        vol.append(_volpath_run(mi, mscene, spp, seed + spp, ref, mask))
    while _upper_error(vol[-1]) <= _upper_error(psf) and spp > 16:
        spp //= 2
        vol.append(_volpath_run(mi, mscene, spp, seed + spp, ref, mask))
    vol.sort(key=lambda v: v["spp"])
    crossing = _first_crossing(vol, psf["rel_rmse"]) if psf["rel_rmse_resolved"] else None
    return {
        "pixels": [scene.camera.width, scene.camera.height],
        "reference_spp": ref.spp * ref.batches,
        "psf": {**psf, "settings": {k: v for k, v in settings.__dict__.items() if k != "ms_weight"}},
        "volpath_probe_64spp": probe,
        "volpath": vol,
        "speedup_measured_lower_bound": _measured_lower_bound(vol, psf),
        "speedup_measured_crossing": None if crossing is None else crossing / psf["seconds"],
    }


def _bound_line(name: str, row: dict) -> str:
    """One scene's measured bound as a line of text."""
    psf, last = row["psf"], row["volpath"][-1]
    crossing = row["speedup_measured_crossing"]
    runs = ", ".join(f"{rmse_text(v)} in {v['seconds']:.3g} s at {v['spp']} spp" for v in row["volpath"])
    return (
        f"{name}: PSF default {rmse_text(psf)} in {psf['seconds']:.2f} s (reference noise "
        f"{psf['ref_noise_rmse']:.3f}, {row['reference_spp']} spp); volpath {runs}; speed-up "
        + (f"{crossing:.3g}x where the runs cross" if crossing is not None else "no crossing")
        + f", measured lower bound {row['speedup_measured_lower_bound']:.3g}x"
        + (f" (volpath {last['seconds']:.3g} s)" if crossing is None else "")
    )


def _summary_line(name: str, row: dict) -> str:
    """One scene's result as a line of text."""
    best, vol = row["best_psf"], row["volpath"]
    t_equal, t_crossing = row["volpath_seconds_at_best_psf_error"], row["volpath_seconds_measured_crossing"]
    head = (
        f"{name}: best PSF setting (grids {best['resolution']} / {best['diffuse_resolution']}, "
        f"step x{best['step_scale']}, {best['spp']} spp) rel RMSE {rmse_text(best)} in "
        f"{best['seconds']:.2f} s; "
    )
    if not row["psf_error_resolved"]:
        return head + (
            f"no PSF setting's error is resolved against the reference ({row['reference_spp']} spp): a "
            f"measured lower bound only, {row['speedup_measured_lower_bound']:.3g}x (volpath's slowest run "
            f"above the noise), fit >= {row['speedup_at_equal_error']:.3g}x"
        )
    return (
        head
        + f"volpath reaches it in {t_equal:.3g} s (fit); speed-up {row['speedup_at_equal_error']:.3g}x"
        + (" (extrapolated)" if row["extrapolated"] else "")
        + (
            f"; measured curve crosses it at {t_crossing:.3g} s: {row['speedup_measured_crossing']:.3g}x"
            if t_crossing is not None
            else "; the measured curve never reaches it: more than "
            f"{row['speedup_measured_lower_bound']:.3g}x (volpath {vol[-1]['rel_rmse']:.3f} in "
            f"{vol[-1]['seconds']:.3g} s at {vol[-1]['spp']} spp)"
        )
        + f"; single scattering alone {rmse_text(row['single_only'])} in "
        f"{row['single_only']['seconds']:.2f} s; reference noise {best['ref_noise_rmse']:.3f}"
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scenes", default=",".join(SCENES))
    p.add_argument("--width", type=int, default=64)
    p.add_argument("--grid", type=int, default=32)
    p.add_argument("--ref-spp", default="512", help="spp per batch, then scene:spp items (512,spot:4096)")
    p.add_argument("--ref-batches", type=int, default=4)
    p.add_argument("--out", type=Path, default=Path("reports/render"))
    p.add_argument("--spp", default="4", help="the PSF renderer's samples per pixel; a list is swept (4,16)")
    p.add_argument("--bound", type=float, default=0.0, help="measure a lower bound: volpath FACTOR x the PSF")
    p.add_argument("--sphere", type=float, default=None, help="point lights' reference sphere, mm")
    args = p.parse_args()
    if args.bound > 0:
        return _bound_main(args)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names, spps = args.scenes.split(","), _spp_list(args.spp)
    fig, axes = plt.subplots(1, len(names), figsize=(5.5 * len(names), 4.2), squeeze=False)
    summary = {}
    for ax, name in zip(axes[0], names, strict=True):
        scene = _scene(name, args)
        ref_spp = _reference_spp(args.ref_spp, name)
        ref = reference(scene, ref_spp, args.ref_batches, max_depth=-1, seed=1)
        mask = _sphere_mask(scene)
        psf = []
        for spp, res, diffuse, scale in itertools.product(spps, (32, 64), (16, 32), (0.5, 1.0, 2.0, 4.0)):
            s = RenderSettings(resolution=res, spp=spp, step_scale=scale, diffuse_resolution=diffuse)
            point = _psf_point(scene, ref, s, mask)
            psf.append(
                {"spp": spp, "resolution": res, "diffuse_resolution": diffuse, "step_scale": scale, **point}
            )
        ss = _psf_point(
            scene, ref, RenderSettings(resolution=64, spp=spps[0], multiple=False), mask, "single"
        )
        smallest = min(_upper_error(q) for q in psf)
        vol = _volpath_curve(scene, ref, mask, smallest)
        t = np.array([v["seconds"] for v in vol])
        e = np.array([v["rel_rmse"] for v in vol])
        ok = e > 0
        amp = float(np.exp(np.mean(np.log(e[ok]) + 0.5 * np.log(t[ok]))))  # e = A / sqrt(t)
        resolved = [q for q in psf if q["rel_rmse_resolved"]]
        chosen = max(resolved or psf, key=lambda q: _measured_speedup(vol, q))  # unresolved: a lower bound
        # timed again on its own: picking the fastest of the sweep by the same timings would favour it
        keys = ("resolution", "diffuse_resolution", "step_scale", "spp")
        retimed = RenderSettings(**{k: chosen[k] for k in keys}, seed=100)
        best = {**chosen, **_psf_point(scene, ref, retimed, mask)}
        t_equal = (amp / max(_upper_error(best), 1e-12)) ** 2  # a lower bound where it is unresolved
        t_crossing = _first_crossing(vol, best["rel_rmse"]) if best["rel_rmse_resolved"] else None
        summary[name] = {
            "pixels": [args.width, args.width],
            "reference_spp": ref_spp * args.ref_batches,
            "psf_error_resolved": bool(best["rel_rmse_resolved"]),
            "volpath": vol,
            "psf": psf,
            "single_only": ss,
            "volpath_fit_A": amp,
            "best_psf": best,
            "volpath_seconds_at_best_psf_error": t_equal,
            "speedup_at_equal_error": t_equal / best["seconds"],
            "volpath_seconds_measured_crossing": t_crossing,
            "speedup_measured_crossing": None if t_crossing is None else t_crossing / best["seconds"],
            "speedup_measured_lower_bound": _measured_lower_bound(vol, best),
            "extrapolated": bool(not e[ok].min() <= _upper_error(best) <= e.max()),
        }
        ax.loglog(t, e, "o-", label=f"volpath (1..{vol[-1]['spp']} spp)")
        ax.loglog(t, amp / np.sqrt(t), ":", color="grey", label="A / sqrt(t)")
        for (res, diffuse), marker in zip(((32, 16), (32, 32), (64, 16), (64, 32)), "sDv^", strict=True):
            pts = [q for q in psf if (q["resolution"], q["diffuse_resolution"]) == (res, diffuse)]
            ax.loglog(
                [q["seconds"] for q in pts],
                [q["rel_rmse"] for q in pts],
                marker,
                label=f"PSF {res}^3, diffuse {diffuse}^3, step x0.5..4, {args.spp} spp",
            )
        ax.loglog([ss["seconds"]], [ss["rel_rmse"]], "kx", label="single scattering only")
        ax.set_title(
            f"{name}: speed-up at equal error {summary[name]['speedup_at_equal_error']:.2g}x", fontsize=9
        )
        ax.set_xlabel("seconds (this machine)")
        ax.set_ylabel("relative RMSE vs volpath reference")
        ax.legend(fontsize=7)
        print(_summary_line(name, summary[name]), flush=True)
    print(
        "scene: best PSF setting, its error and seconds; speed-up at the measured crossing / measured lower "
        "bound / fit"
    )
    for name, row in summary.items():
        b = row["best_psf"]
        crossing = row["speedup_measured_crossing"]
        print(
            f"{name}: grids {b['resolution']} / {b['diffuse_resolution']}, step x{b['step_scale']}, "
            f"{b['spp']} spp; "
            f"{rmse_text(b)} in {b['seconds']:.2f} s; "
            + (f"{crossing:.3g}x" if crossing is not None else "no crossing")
            + f" / >= {row['speedup_measured_lower_bound']:.3g}x / "
            + ("fit " if row["psf_error_resolved"] else "fit >= ")
            + f"{row['speedup_at_equal_error']:.3g}x"
        )
    fig.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "tradeoff.png", dpi=90)
    (args.out / "tradeoff.json").write_text(json.dumps(summary, indent=2, default=float))
    if list(args.out.glob("*/metrics.json")):  # a report from `mspsf render-report` is there: redraw it
        print(f"report: {write_render_report(args.out)}")


def _bound_main(args: argparse.Namespace) -> None:
    """``--bound``: every scene's measured lower bound (or crossing) at the PSF renderer's default."""
    spps = _spp_list(args.spp)
    if len(spps) != 1:
        raise SystemExit(f"--bound takes one --spp (the default's), not {args.spp!r}")
    settings = RenderSettings(resolution=64, spp=spps[0])
    summary = {}
    for name in args.scenes.split(","):
        scene = _scene(name, args)
        ref = reference(scene, _reference_spp(args.ref_spp, name), args.ref_batches, max_depth=-1, seed=1)
        summary[name] = _bound_scene(scene, ref, _sphere_mask(scene), settings, args.bound)
        print(_bound_line(name, summary[name]), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"tradeoff_bound_{args.width}.json"
    path.write_text(json.dumps(summary, indent=2, default=float))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
