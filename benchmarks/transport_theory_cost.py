"""What the transport column adds to the validation report: one solve per b, then the store.

    OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python benchmarks/transport_theory_cost.py

For each b of the default :class:`~mspsf.runs.validation.ValidationConfig` (the validation's tank,
bins and check distances; a 10,000-photon Monte Carlo only for its dataset's bins and attributes)
the transport column of the theory table (:func:`mspsf.runs.transport_theory.transport_fwhm_for_dataset`)
is computed twice with a fresh temporary store: the first call solves (and maps the annuli onto the
laser-plane bins, 0.05 s), the second loads. Seconds on this machine.
"""

from __future__ import annotations

import tempfile
import time

from mspsf.mc import TallyGrid, simulate
from mspsf.runs.transport_theory import transport_fwhm_for_dataset
from mspsf.runs.validation import ValidationConfig
from mspsf.store import Store


def main() -> int:
    config = ValidationConfig()
    grid = TallyGrid(dx=config.dx, dz=config.dz, dy=config.dy)
    distances = list(config.check_distances)
    totals = [0.0, 0.0]
    with tempfile.TemporaryDirectory() as folder:
        store = Store(folder)
        for b in config.scatterings:
            ds = simulate(config.tank(b), 10_000, seed=1, tallies=("fluence",), grid=grid, progress=False)
            ds = ds.to_dataset()
            seconds = []
            for _ in range(2):
                start = time.perf_counter()
                widths = transport_fwhm_for_dataset(ds, distances, store=store)
                seconds.append(time.perf_counter() - start)
            totals = [t + s for t, s in zip(totals, seconds, strict=True)]
            print(
                f"b = {b:g} /mm: solve and store {seconds[0]:.1f} s, from the store {seconds[1]:.2f} s; "
                f"FWHM {', '.join(f'{w:.2f}' for w in widths)} mm at {distances} mm",
                flush=True,
            )
    print(
        f"all {len(config.scatterings)} b: {totals[0]:.1f} s the first time, {totals[1]:.2f} s from the store"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
