"""The width models (issue 25) at the example sweep's points, against its Monte Carlo with radial tallies.

    MSPSF_STORE=/path/to/store nice .venv/bin/python studies/sweep_width_model.py [SWEEP.toml]

For each point of the sweep file (default ``examples/sweep_b_g.toml``: b 0.01-1 /mm, g 0.5-0.95, 4e6
photons in 4 batches, the tank of the width models: a = 0.0003 /mm, 184 mm, 5 degree filter) the same
Monte Carlo run is made with the radial tallies instead of the slab ones (4 mm x bins, 1 mm annuli to
the walls; through the store, so a second call loads it). At each sweep distance the Monte Carlo's
widths of the scattered light (first collisions out, :func:`mspsf.validate.radial.radial_width_table`,
95 % jackknife intervals over the batches) are set beside the models: the rms radii
(:func:`mspsf.model.width_model.width_model`) and the core FWHMs
(:func:`mspsf.validate.core_width.core_fwhm`). A width counts as resolved when it is finite and its
interval's half-width is at most 10 % of it (the sweep's rule); a resolved width passes when the model
lies in ``[0.95 low, 1.05 high]`` (issue 25: the Monte Carlo's interval plus 5 %). Prints one line per
point and quantity and the counts. Lengths in mm.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from width_model_fit import TOLERANCE  # the cross-check's: the interval widened by 5 % each side

from mspsf.mc import TallyGrid
from mspsf.model.width_model import width_model
from mspsf.runs.mc_batches import run_batches
from mspsf.runs.sweep_spec import load_sweep
from mspsf.store import Store
from mspsf.validate.core_width import core_fwhm
from mspsf.validate.radial import radial_width_table
from mspsf.validate.radial_profiles import radial_profiles

DEFAULT_SWEEP = Path(__file__).resolve().parents[1] / "examples" / "sweep_b_g.toml"
DR = 1.0
"""Annulus width of the radial tallies, mm (the width models' Monte Carlo reading)."""
RESOLVED = 0.10
"""A width is resolved when its 95 % interval's half-width is at most this fraction of it."""
MODELS = {
    "fluence rms": (
        "radial_fluence",
        "rms_radius",
        lambda b, g, x: float(width_model("fluence_rms", b, g, x)),
    ),
    "events rms": ("radial_slice", "rms_radius", lambda b, g, x: float(width_model("events_rms", b, g, x))),
    "fluence core FWHM": (
        "radial_fluence",
        "fwhm_smooth",
        lambda b, g, x: core_fwhm("fluence_fwhm", b, g, x),
    ),
    "events core FWHM": ("radial_slice", "fwhm_smooth", lambda b, g, x: core_fwhm("events_fwhm", b, g, x)),
}
"""Each model: the Monte Carlo variable, its width statistic, and the model (b 1/mm, g, x mm) -> mm."""


def judged(value: float, low: float, high: float, model: float) -> str:
    """``"unresolved"``, ``"ok"`` or ``"OUT"`` for one Monte Carlo width and its model (module docstring)."""
    if not (np.isfinite(value) and np.isfinite(low) and np.isfinite(high)):
        return "unresolved"
    if 0.5 * (high - low) > RESOLVED * value:
        return "unresolved"
    return "ok" if (1 - TOLERANCE) * low <= model <= (1 + TOLERANCE) * high else "OUT"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", nargs="?", default=str(DEFAULT_SWEEP), help="sweep file (TOML)")
    args = parser.parse_args()
    try:
        spec = load_sweep(args.sweep)
    except ValueError as error:
        parser.error(str(error))
    store = Store()
    distances = list(spec.distances)
    counts = {name: {"ok": 0, "OUT": 0, "unresolved": 0} for name in MODELS}
    for point in spec.points():
        run = spec.run_spec(point)
        run = dataclasses.replace(run, tallies=("radial",), grid=TallyGrid(dx=run.grid.dx, dr=DR))
        start = time.perf_counter()
        ds = run_batches(run, store)
        medium = run.tank.medium
        b, g = medium.scattering, medium.phase.g
        nr = int(ds.sizes["r"])
        r_edges = np.arange(nr + 1) * float(ds.attrs["dr_mm"])
        print(
            f"b {b:g} /mm, g {g:g}: {ds.attrs['photons']:.3g} photons ({time.perf_counter() - start:.0f} s)"
        )
        for name, (variable, statistic, model_of) in MODELS.items():
            mc = ds[variable].transpose("batch", "order", "r", "x").values
            profiles = radial_profiles(mc, ds["x"].values, distances, orders="scattered")
            cells = []
            for i, x in enumerate(distances):
                est = radial_width_table(r_edges, profiles[:, i], statistics=(statistic,))[statistic]
                model = model_of(b, g, x)
                verdict = judged(est.value, est.low, est.high, model)
                counts[name][verdict] += 1
                cells.append(
                    f"{x:.0f}: model {model:.4g} vs {est.value:.4g} [{est.low:.4g}, {est.high:.4g}] {verdict}"
                )
            print(f"  {name:<18} " + "; ".join(cells), flush=True)
    for name, c in counts.items():
        resolved = c["ok"] + c["OUT"]
        print(f"{name}: model inside [0.95 low, 1.05 high] at {c['ok']} of {resolved} resolved widths "
              f"({c['unresolved']} unresolved)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
