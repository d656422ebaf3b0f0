"""The theory table's transport check (tests/runs/test_validation_theories.py) on seed sets nobody chose.

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python studies/transport_theory_seeds.py --sets 5

Each set is the test's Monte Carlo (the validation's tank at b = 0.2 /mm, 4 batches of 1e6 photons,
first seed from os.urandom) and prints, at 60 and 120 mm, where the transport FWHM of the scattered
fluence (the test's cheap solver) lies in the MC's 95 % jackknife interval, as (transport - MC) / half
width (inside: |score| <= 1), and the same for the solver given b 5 % high. Lengths in mm.
"""

from __future__ import annotations

import argparse
import dataclasses
import os

import xarray as xr

from mspsf import validate as va
from mspsf.mc import TallyGrid, simulate
from mspsf.model.transport import TransportDiscretisation
from mspsf.runs.transport_theory import transport_fwhm_for_dataset
from mspsf.runs.validation import ValidationConfig

DISTANCES = [60.0, 120.0]
COARSE = TransportDiscretisation(nodes=3, modes=12, k_per_decade=4)


def scores(seed: int) -> tuple[list[float], list[float]]:
    """(transport - MC) / half-width of the MC's interval at DISTANCES, right b and b 5 % high."""
    config = ValidationConfig(scatterings=(0.2,))
    grid = TallyGrid(dx=config.dx, dz=config.dz, dy=config.dy)
    batches = [
        simulate(config.tank(0.2), 1_000_000, seed=seed + i, tallies=("fluence",), grid=grid, progress=False)
        for i in range(4)
    ]
    ds = xr.concat(
        [b.to_dataset() for b in batches],
        dim="batch",
        compat="override",
        combine_attrs="override",
        coords="minimal",
    )
    mc = va.widths_from_dataset(ds, DISTANCES, variable="fluence_scattered", statistics=("fwhm",))
    half = (mc["fwhm_high"].values - mc["fwhm_low"].values) / 2.0
    medium = config.medium(0.2)
    out = []
    for m in (medium, dataclasses.replace(medium, scattering=1.05 * medium.scattering)):
        t = transport_fwhm_for_dataset(ds, DISTANCES, medium=m, discretisation=COARSE)
        out.append(list((t - mc["fwhm"].values) / half))
    return out[0], out[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", type=int, default=5)
    args = parser.parse_args()
    for _ in range(args.sets):
        seed = int.from_bytes(os.urandom(4), "little") % 2**31
        right, wrong = scores(seed)
        print(
            f"seed {seed}: right b {', '.join(f'{s:+.2f}' for s in right)}; "
            f"b x1.05 {', '.join(f'{s:+.2f}' for s in wrong)}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
