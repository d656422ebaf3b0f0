"""How far a truncation of the HG phase function moves the multiple scattering, by volpath alone.

    .venv/bin/python studies/render_truncation.py [--batches 16] [--spp 2048] [--width 16]

A truncation writes HG as ``f delta + (1 - f) p*``; light scattered into the delta goes on as if
unscattered, so the transport is that of a medium with scattering ``b (1 - f)`` and phase ``p*``, which
volpath renders exactly (``p*`` tabulated in ``cos theta``, Mitsuba's ``tabphase``; checked against
``hg`` at g = 0.3: within 0.6 % on two seeds). Its multiple scattering is that total minus the same
medium's ``max_depth = 2`` with the delta events counted as extinction (absorption ``a + b f``), as in
``studies/render_error_budget.py``'s ``split``; per batch (the same seed for all four renders) the
truncation's multiple scattering minus HG's, over HG's; mean and standard error over the batches.

Truncations: ``delta-Eddington`` (``f = g^2``, ``p* = HG_{g/(1+g)}``, the renderer's default),
``g^4`` (``f = g^4``, ``p* = HG_{(g - f)/(1 - f)}``) and ``flat theta_c`` (``p*`` is HG beyond the angle
``theta_c`` and flat inside it, ``f`` the peak above the flat top: ``(1 - f) p* = HG`` at every angle
beyond ``theta_c``, so the camera's event at side angles is HG's exactly; the mean cosine is kept to
within the peak's ``int (1 - mu) (HG - HG(mu_c))``). Scenes: the homogeneous cubes of the tests
(optical depth 2.25, g 0.8; 5, g 0.85; 16x16) and the 20 cube.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

import mspsf  # noqa: F401
from mspsf.render.mitsuba_ref import _mi, mitsuba_scene_dict
from mspsf.render.scenes import homogeneous_cube
from mspsf.scene import HenyeyGreenstein, Medium

MU = np.linspace(-1.0, 1.0, 4001)
"""The tabulation's cosines."""


def hg(g: float, mu: np.ndarray) -> np.ndarray:
    """HG's phase function (1/sr)."""
    return (1.0 - g * g) / (4.0 * math.pi * (1.0 + g * g - 2.0 * g * mu) ** 1.5)


def flat_top(g: float, theta_c: float) -> tuple[float, np.ndarray]:
    """(f, p* on :data:`MU`) of the flat-top truncation at ``theta_c`` (radians)."""
    mu_c = math.cos(theta_c)
    top = hg(g, np.array(mu_c))
    p = np.minimum(hg(g, MU), top)
    f = 1.0 - float(2.0 * math.pi * np.trapezoid(p, MU))
    return f, p / (1.0 - f)


def truncations(g: float) -> dict[str, tuple[float, np.ndarray | float]]:
    """name -> (f, p* on :data:`MU` or the HG mean cosine of p*)."""
    out: dict[str, tuple[float, np.ndarray | float]] = {"delta-Eddington": (g * g, g / (1.0 + g))}
    for m in (3, 4, 5, 6):
        fm = g**m
        out[f"g^{m}"] = (fm, (g - fm) / (1.0 - fm))
    for deg in (15, 25, 35):
        out[f"flat {deg}"] = flat_top(g, math.radians(deg))
        rest = out[f"flat {deg}"][1]
        g_rest = float(2.0 * math.pi * np.trapezoid(MU * rest, MU))
        kept = (g - g_rest) / (1.0 - g_rest)  # f' + (1 - f') g* = g
        out[f"flat {deg}, g kept"] = (kept, rest)
    return out


def _phase(rest: np.ndarray | float) -> dict:
    if isinstance(rest, float):
        return {"type": "hg", "g": rest}
    return {"type": "tabphase", "values": ",".join(f"{v:.9g}" for v in rest)}


def shift(scene, f: float, rest, spp: int, batches: int, seed: int) -> tuple[float, float]:
    """(mean, standard error) over batches of the truncation's multiple scattering minus HG's, over HG's."""
    mi = _mi()
    med = scene.medium
    dicts = []
    for absorption, depth in ((med.absorption, -1), (med.absorption + med.scattering * f, 2)):
        medium = Medium(absorption, med.scattering * (1 - f), HenyeyGreenstein(0.5))  # phase replaced below
        s = dataclasses.replace(scene, medium=medium)
        d = mitsuba_scene_dict(s, depth)
        d["medium"]["phase"] = _phase(rest)
        dicts.append(d)
    dicts += [mitsuba_scene_dict(scene, -1), mitsuba_scene_dict(scene, 2)]
    renders = [mi.load_dict(d) for d in dicts]
    diffs, hgs = [], []
    for b in range(batches):
        total, single, full, once = (
            float(np.sum(np.asarray(mi.render(r, spp=spp, seed=seed * 1000 + b), np.float64)[..., 0]))
            for r in renders
        )
        diffs.append((total - single) - (full - once))
        hgs.append(full - once)
    d = np.array(diffs) / np.mean(hgs)
    return float(d.mean()), float(d.std(ddof=1) / math.sqrt(batches))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batches", type=int, default=16)
    p.add_argument("--spp", type=int, default=2048)
    p.add_argument("--width", type=int, default=16)
    p.add_argument("--seed", type=int, default=5)
    p.add_argument("--cubes", default="2.25:0.8,5:0.85,20:0.85")
    p.add_argument("--only", default="", help="truncation names separated by ';' (default all)")
    a = p.parse_args()
    for item in a.cubes.split(","):
        tau, g = (float(v) for v in item.split(":"))
        scene = homogeneous_cube(tau, g, a.width)
        for name, (f, rest) in truncations(g).items():
            if a.only and name not in a.only.split(";"):
                continue
            mean, err = shift(scene, f, rest, a.spp, a.batches, a.seed)
            print(
                f"cube {tau:g}, g {g:g}, {name} (f {f:.3f}): multiple scattering {mean:+.3f} +- {err:.3f} "
                f"({a.batches} x {a.spp} spp, {a.width}x{a.width})",
                flush=True,
            )


if __name__ == "__main__":
    main()
