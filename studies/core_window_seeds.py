"""The smooth-core FWHM of the radial tallies over independent seeds: its scatter against its
jackknife standard error (issue 23: the entries that failed calibration runs by +5 to +18 sigma).

For each seed the quick default's main run of each b (1e7 photons in 8 batches, cached in the store,
e.g. the calibration runs' seeds 2000-2019) gives ``fwhm_core_radial_*`` at the check distances with
its jackknife standard error. Printed per entry: the values' mean, their standard deviation over the
seeds, the median standard error, their ratio (about 1 when the error describes the scatter), and the
largest |value - mean of the others| / sqrt(se^2 + se_others^2) (a z score of one seed against the
rest).

    python studies/core_window_seeds.py --store /path/to/store --seeds 2000-2019
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from mspsf.runs.mc_batches import run_batches
from mspsf.runs.validation import ValidationConfig, main_run_spec
from mspsf.store import Store
from mspsf.validate.radial_analysis import RadialOptions, radial_widths_from_dataset

VARIABLES = ("radial_fluence", "radial_slice")


def seeds_parser(description: str) -> argparse.ArgumentParser:
    """The seed studies' common options: ``--store`` and ``--seeds`` (a range such as 2000-2019, the
    calibration runs' seeds)."""

    def seed_range(text: str) -> list[int]:
        low, _, high = text.partition("-")
        return list(range(int(low), int(high or low) + 1))

    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--store", required=True)
    parser.add_argument("--seeds", type=seed_range, default=seed_range("2000-2019"))
    return parser


def main() -> None:
    parser = seeds_parser(__doc__.splitlines()[0])
    parser.add_argument("--b", type=float, nargs="+", default=[0.05, 0.1, 0.2])
    args = parser.parse_args()
    store = Store(args.store)
    config = ValidationConfig()
    values: dict[tuple, list[tuple[float, float]]] = {}
    for seed in args.seeds:
        seeded = dataclasses.replace(config, seed=seed)
        for b in args.b:
            main_run = run_batches(main_run_spec(seeded, b), store)
            for variable in VARIABLES:
                table = radial_widths_from_dataset(
                    main_run, list(config.check_distances), RadialOptions(variable=variable)
                )
                for i, x in enumerate(config.check_distances):
                    key = (variable, b, x)
                    value = float(table["fwhm_smooth"].values[i])
                    stderr = float(table["fwhm_smooth_stderr"].values[i])
                    values.setdefault(key, []).append((value, stderr))
        print(f"seed {seed} done", flush=True)
    print("entry | seeds | mean mm | sd over seeds | median se | sd / se | max |z| vs the others")
    for (variable, b, x), pairs in sorted(values.items()):
        v, se = np.array(pairs).T
        ok = np.isfinite(v) & np.isfinite(se)
        v, se = v[ok], se[ok]
        if v.size < 3:
            print(f"fwhm_core_{variable}[b={b:g},x={x:g}] | {v.size} | unresolved")
            continue
        others_se = np.median(se) / np.sqrt(v.size - 1)
        z = [(v[i] - np.delete(v, i).mean()) / np.hypot(se[i], others_se) for i in range(v.size)]
        print(
            f"fwhm_core_{variable}[b={b:g},x={x:g}] | {v.size} | {v.mean():.4g} | {v.std(ddof=1):.3g} | "
            f"{np.median(se):.3g} | {v.std(ddof=1) / np.median(se):.2f} | {np.max(np.abs(z)):.2f}"
        )


if __name__ == "__main__":
    main()
