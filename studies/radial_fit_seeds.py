"""The radial s0/k fit over independent seeds: the FWHM curve it fits, distance by distance, and the
fit's values, each scatter against its jackknife standard error (issue 23: s0 and k of the radial
slice at b = 0.4611 scattered 3.4-4.5 times their errors over the 20 calibration runs).

    python studies/radial_fit_seeds.py --store STORE --seeds 2000-2019 --b 0.4611
"""

from __future__ import annotations

import dataclasses

import numpy as np
from core_window_seeds import seeds_parser  # studies/ is on the path when run as a script

from mspsf import validate as va
from mspsf.runs.mc_batches import run_batches
from mspsf.runs.validation import ValidationConfig, main_run_spec
from mspsf.store import Store
from mspsf.validate.radial_analysis import RadialOptions, radial_fwhm_curve, radial_shift_factor


def main() -> None:
    parser = seeds_parser(__doc__.splitlines()[0])
    parser.add_argument("--b", type=float, default=0.4611)
    parser.add_argument("--variable", default="radial_slice")
    args = parser.parse_args()
    config = ValidationConfig()
    store = Store(args.store)
    curves, fits = [], []
    for seed in args.seeds:
        main_run = run_batches(main_run_spec(dataclasses.replace(config, seed=seed), args.b), store)
        distances = va.default_distances(main_run["x"].values)
        curve = radial_fwhm_curve(main_run, distances, RadialOptions(variable=args.variable))
        fit = radial_shift_factor(curve, config.medium(args.b))
        curves.append((curve.value, curve.stderr))
        fits.append((fit.s0.value, fit.s0_interval.stderr, fit.k.value, fit.k_interval.stderr))
    values, errors = (np.array(a) for a in zip(*curves, strict=True))
    print(f"{args.variable}, b = {args.b:g} /mm, {len(args.seeds)} seeds")
    print("x mm | mean FWHM mm | sd over seeds | median se | sd / se")
    for j, x in enumerate(distances):
        v, se = values[:, j], errors[:, j]
        ok = np.isfinite(v) & np.isfinite(se)
        if ok.sum() >= 3:
            ratio = v[ok].std(ddof=1) / np.median(se[ok])
            spread, typical = v[ok].std(ddof=1), np.median(se[ok])
            print(f"{x:g} | {v[ok].mean():.4g} | {spread:.3g} | {typical:.3g} | {ratio:.2f}")
    s0, s0_se, k, k_se = np.array(fits).T
    print(f"s0 mfp: mean {s0.mean():.4g}, sd {s0.std(ddof=1):.3g}, median se {np.median(s0_se):.3g}")
    print(f"k: mean {k.mean():.4g}, sd {k.std(ddof=1):.3g}, median se {np.median(k_se):.3g}")


if __name__ == "__main__":
    main()
