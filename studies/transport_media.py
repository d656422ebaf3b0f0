"""The six media of the transport cross-validation (docs/transport.md) and their Monte Carlo runs.

    OMP_NUM_THREADS=1 .venv/bin/python studies/transport_media.py --photons 1e7

Runs the project's Monte Carlo (radial tallies, 4 mm x bins, 1 mm annuli, the 5 degree filter of the
validation) for each medium in seed batches through the store (``$MSPSF_STORE`` or ``./store``), so a
second call, or :mod:`studies.transport_crosscheck`, loads them. Prints the seconds per medium.
Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

import argparse
import time

from mspsf.scene import HenyeyGreenstein, Medium, Tank

ABSORPTION = 0.0003
LENGTH = 184.0
MAX_ANGLE = 5.0
DX = 4.0
DR = 1.0
BATCHES = 8
WIDTH = 1000.0
R_MAX = 500.0
SEED = 25
MEDIA = {
    "b0.05_g0.9": Medium(ABSORPTION, 0.05, HenyeyGreenstein(0.9)),
    "b0.1_g0.9": Medium(ABSORPTION, 0.1, HenyeyGreenstein(0.9)),
    "b0.2_g0.9": Medium(ABSORPTION, 0.2, HenyeyGreenstein(0.9)),
    "b0.4611_g0.9": Medium(ABSORPTION, 0.4611, HenyeyGreenstein(0.9)),
    "b0.05_g0.5": Medium(ABSORPTION, 0.05, HenyeyGreenstein(0.5)),
    "b0.1_g0.8": Medium(ABSORPTION, 0.1, HenyeyGreenstein(0.8)),
}
"""The validation's four b at g = 0.9 and two less forward media in the regime between the SAA and
diffusion (transport depth 4.5 and 3.6 at 180 mm)."""


def run_spec(medium: Medium, photons: int, seed: int = SEED, width: float = WIDTH):
    """The Monte Carlo run of one medium: radial tallies to 500 mm, the validation's filter, a tank of
    ``width`` x ``width`` mm (default: the default tank, whose annuli end at its walls; a wider tank
    tests the walls' effect on the same annuli)."""
    from mspsf.mc import TallyGrid
    from mspsf.runs.mc_batches import RunSpec

    return RunSpec(
        Tank(medium, length=LENGTH, width=width, height=width),
        photons,
        BATCHES,
        seed,
        ("radial",),
        MAX_ANGLE,
        TallyGrid(dx=DX, dr=DR) if width == WIDTH else TallyGrid(dx=DX, dr=DR, r_max=R_MAX),
    )


def mc_dataset(medium: Medium, photons: int, width: float = WIDTH):
    """The stacked batches of one medium (simulated, or loaded from the store)."""
    from mspsf.runs.mc_batches import run_batches
    from mspsf.store import Store

    return run_batches(run_spec(medium, photons, width=width), Store())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photons", type=float, default=1e7, help="photons per medium (8 batches)")
    parser.add_argument("--only", nargs="+", choices=list(MEDIA), default=list(MEDIA))
    parser.add_argument("--width", type=float, default=WIDTH, help="tank width and height, mm")
    args = parser.parse_args()
    for name in args.only:
        start = time.perf_counter()
        ds = mc_dataset(MEDIA[name], int(args.photons), args.width)
        print(
            f"{name}: {ds.attrs['photons']:.3g} photons, simulated {ds.attrs['seconds']:.1f} s, "
            f"this call {time.perf_counter() - start:.1f} s",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
