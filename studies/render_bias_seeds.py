"""The multiple-scattering bias of the renderer's test scenes over seed sets nobody chose.

    .venv/bin/python studies/render_bias_seeds.py [--sets 5 --spp 32 --seeds 1,2,3]

What the windows of ``tests/render/test_render_ms_bounds.py`` and ``test_render_homogeneous.py`` are
derived from: per scene (the thin box, the plume at 16x16 on its 16^3 and on its 32^3 density grid, the
cubes of optical depth 2.25 and 5) and per seed set (a volpath reference seed and a renderer seed,
drawn at random unless ``--seeds`` names them), the mean relative bias of the multiple-scattering image
against
:func:`mspsf.render.mitsuba_ref.multiple_reference` at the tests' sample counts, with the reference's
stated standard error; then the mean over the sets (the scene's model error), their standard deviation
(the spread, both Monte Carlos' noise) and range. ``--renderer-seeds`` instead renders one reference
with that many renderer seeds (the renderer's own jitter). ``$MSPSF_STORE`` is not used: the
references are rendered fresh.
"""

from __future__ import annotations

import argparse
import secrets
from collections.abc import Callable

import numpy as np

from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import multiple_reference
from mspsf.render.renderer import RenderSettings, render
from mspsf.render.scene import RenderScene
from mspsf.render.scenes import build_scene, homogeneous_cube, thin_box

CASES: dict[str, tuple[Callable[[], RenderScene], int, int]] = {
    "thin": (thin_box, 4096, 16),
    "dense": (lambda: build_scene("plume", 16, 16, 16), 1024, 16),
    "plume 32": (lambda: build_scene("plume", 16, 16, 32), 1024, 16),
    "tau 2.25": (lambda: homogeneous_cube(2.25, 0.8, 16), 2048, 16),
    "tau 5": (lambda: homogeneous_cube(5.0, 0.85, 16), 2048, 16),
}
"""Scene, volpath spp per batch, batches: the tests' settings."""


def _bias(scene: RenderScene, ref, spp: int, seed: int) -> tuple[float, float]:
    psf = render(scene, RenderSettings(resolution=32, spp=spp, seed=seed, ms_skip=0.0))
    m = image_metrics(psf.multiple, ref.mean, ref.stderr)
    return m["rel_bias"], m["rel_bias_err"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sets", type=int, default=5, help="seed sets drawn at random (default 5)")
    p.add_argument("--seeds", default="", help="comma-separated seeds instead of random ones")
    p.add_argument("--spp", type=int, default=32, help="renderer samples per pixel (default 32)")
    p.add_argument("--renderer-seeds", type=int, default=0, help="renderer seeds on one reference instead")
    p.add_argument("--cases", default=",".join(CASES), help=f"comma-separated of {', '.join(CASES)}")
    args = p.parse_args()
    cases = args.cases.split(",")
    if unknown := [c for c in cases if c not in CASES]:
        p.error(f"--cases {','.join(unknown)}; valid: {', '.join(CASES)}")
    chosen = [int(s) for s in args.seeds.split(",") if s]
    seeds = chosen or [secrets.randbelow(10**6) for _ in range(args.sets)]
    print(f"seeds {seeds}, renderer {args.spp} spp", flush=True)
    for name in cases:
        make, spp, batches = CASES[name]
        if args.renderer_seeds:
            ref = multiple_reference(make(), spp, batches, seed=seeds[0])
            rows = [_bias(make(), ref, args.spp, s) for s in range(args.renderer_seeds)]
        else:
            rows = [_bias(make(), multiple_reference(make(), spp, batches, seed=s), args.spp, s % 1000)
                    for s in seeds]  # fmt: skip
        bias = np.array([b for b, _ in rows])
        print(
            f"{name}: bias {' '.join(f'{b:+.3f}' for b in bias)}; mean {bias.mean():+.4f}, spread "
            f"{bias.std(ddof=1):.4f}, range {bias.min():+.3f} to {bias.max():+.3f}; reference's stated error "
            f"{np.mean([e for _, e in rows]):.4f} (volpath {batches} x {spp} spp, 16x16)",
            flush=True,
        )


if __name__ == "__main__":
    main()
