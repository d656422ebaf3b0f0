"""The multiple-scattering readings in homogeneous cubes, where only the model can be wrong.

    .venv/bin/python studies/homogeneous_cubes.py [--width 64 --ref-spp 256 --grids 32,64]

:func:`mspsf.render.scenes.homogeneous_cube`: a 1000 mm cube of homogeneous medium (albedo 0.99, HG
phase) lit by the cloud scene's sun and seen face-on from the cloud's camera, at three optical depths
across: 2.25 (HG g = 0.8, the spot's optical depth and phase), 5 and 20 (g = 0.85, the cloud's phase).
Nothing here is heterogeneous, so what is left of the error is the model's and the diffuse field's
discretisation (the diffuse grid, ``--grids``). Per cube, reading and diffuse grid: the multiple
scattering's mean relative bias against volpath full minus ``max_depth = 2`` (independent seeds,
``--batches`` x ``--ref-spp`` each, cached; one standard error) and the whole image's relative RMSE with
the reference noise subtracted. Readings: the corrected reading (no diffuse light) and the default
(ordinates: the delta-Eddington split with the rest solved by discrete ordinates); the retired readings'
numbers are in docs/renderer.md. Lengths in mm.
"""

from __future__ import annotations

import argparse
import os

from mspsf.render.compare import rmse_text
from mspsf.render.renderer import RenderSettings
from mspsf.render.scenes import homogeneous_cube
from mspsf.render.side_by_side import compare_readings
from mspsf.render.weights import MSWeight

CUBES = ((2.25, 0.8), (5.0, 0.85), (20.0, 0.85))
"""(optical depth across, HG g)."""

READINGS = (MSWeight.corrected(), MSWeight())
"""The corrected reading, the default."""


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--width", type=int, default=64, help="image width and height, pixels (default 64)")
    p.add_argument("--ref-spp", type=int, default=256, help="volpath spp per batch (default 256)")
    p.add_argument("--batches", type=int, default=4, help="volpath batches (default 4)")
    p.add_argument("--grids", default="32,64", help="diffuse grids to try, comma-separated (default 32,64)")
    a = p.parse_args()
    try:
        grids = [int(v) for v in a.grids.split(",")]
    except ValueError:
        p.error(f"--grids {a.grids!r}; valid: comma-separated integers >= 2")
    if a.width < 4 or a.ref_spp < 1 or a.batches < 2 or min(grids) < 2:
        p.error("valid: --width >= 4, --ref-spp >= 1, --batches >= 2, --grids integers >= 2")
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    print(f"volpath {a.batches} x {a.ref_spp} spp per reference, {a.width}x{a.width} pixels, light grid 64^3")
    for tau, g in CUBES:
        scene = homogeneous_cube(tau, g, a.width)
        for grid in grids:
            settings = RenderSettings(resolution=max(64, grid), diffuse_resolution=grid)
            for row in compare_readings(scene, settings, READINGS, a.ref_spp, a.batches):
                ms, whole = row["multiple"], row["whole"]
                print(
                    f"{scene.name}, {row['reading']}, diffuse grid {grid}^3: multiple scattering bias "
                    f"{ms['rel_bias']:+.3f} +- {ms['rel_bias_err']:.3f}; whole-image RMSE {rmse_text(whole)} "
                    f"(reference noise {whole['ref_noise_rmse']:.3f})",
                    flush=True,
                )


if __name__ == "__main__":
    main()
