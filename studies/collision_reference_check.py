"""The forced-collision reference against volpath in the homogeneous scenes where volpath resolves it.

    .venv/bin/python studies/collision_reference_check.py --scenes spot,room --width 64

For each scene: :func:`mspsf.render.collision_reference.forced_collision_orders` (``--spp`` x
``--batches``, ``--orders``) against volpath's cached references (``--ref-spp`` x 4, full depth seed 1
and ``max_depth = 2`` seed 2, as the render report renders them): the single scattering against
``max_depth = 2`` and the orders >= 2 against the difference of the two, each as a whole-image bias
with one standard error (both estimates' errors in quadrature), over the pixels that no reference
sphere covers (``sphere_footprint``). The room's reference draws its point light as a 15 mm sphere
(the haze's as a 2 mm one), the forced collisions as a point: their single scattering differs by the sphere's
share (docs/renderer.md, error budget). No pass/fail.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from mspsf.render.collision_reference import forced_collision_orders
from mspsf.render.compare import image_metrics
from mspsf.render.mitsuba_ref import reference
from mspsf.render.scene import RenderScene
from mspsf.render.scenes import SCENES, build_scene
from mspsf.render.side_by_side import sphere_footprint


def _bias(mine: np.ndarray, mine_err: np.ndarray, theirs: np.ndarray, theirs_err: np.ndarray, mask) -> str:
    m = image_metrics(mine, theirs, np.hypot(mine_err, theirs_err), mask)
    return f"{m['rel_bias']:+.2%} +- {m['rel_bias_err']:.2%}"


def check(scene: RenderScene, spp: int, batches: int, orders: int, ref_spp: int) -> None:
    """Print the single and multiple scattering's biases of the forced collisions against volpath."""
    start = time.perf_counter()
    forced = forced_collision_orders(scene, spp, batches, orders=orders, seed=1)
    seconds = time.perf_counter() - start
    full = reference(scene, ref_spp, 4, max_depth=-1, seed=1)
    single = reference(scene, ref_spp, 4, max_depth=2, seed=2)
    mask = ~sphere_footprint(scene)
    multiple = forced.summed(2)
    last = float(forced.mean[-1][mask].sum() / forced.mean[0][mask].sum())
    print(
        f"{scene.name}: forced collisions {batches} x {spp} spp, {orders} orders in {seconds:.1f} s (the "
        f"last {last:.1e} of the first); volpath 4 x {ref_spp} spp"
    )
    first = _bias(forced.mean[0], forced.stderr[0], single.mean, single.stderr, mask)
    print(f"  single scattering against max_depth = 2: {first}")
    volpath_ms, volpath_err = full.mean - single.mean, np.hypot(full.stderr, single.stderr)
    higher = _bias(multiple.mean, multiple.stderr, volpath_ms, volpath_err, mask)
    print(f"  orders >= 2 against volpath's difference: {higher}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", default="spot,room", help="comma-separated homogeneous scenes")
    parser.add_argument("--width", type=int, default=64, help="image width and height, pixels (>= 4)")
    parser.add_argument("--spp", type=int, default=256, help="forced-collision spp per batch (>= 1)")
    parser.add_argument("--batches", type=int, default=4, help="forced-collision batches (>= 2)")
    parser.add_argument("--orders", type=int, default=40, help="scattering orders traced (>= 2)")
    parser.add_argument("--ref-spp", type=int, default=4096, help="volpath spp per batch (>= 1)")
    args = parser.parse_args()
    names = [n.strip() for n in args.scenes.split(",") if n.strip()]
    unknown = [n for n in names if n not in SCENES]
    if unknown or not names:
        parser.error(f"--scenes {args.scenes!r}: valid names are {', '.join(SCENES)}")
    if args.width < 4 or min(args.spp, args.ref_spp) < 1 or args.batches < 2 or args.orders < 2:
        parser.error("valid: --width >= 4, --spp, --ref-spp >= 1, --batches, --orders >= 2")
    for name in names:
        scene = build_scene(name, args.width, args.width, 32)
        if scene.density is not None:
            print(f"{name}: skipped (a density grid; the forced collisions need a homogeneous medium)")
            continue
        check(scene, args.spp, args.batches, args.orders, args.ref_spp)


if __name__ == "__main__":
    main()
