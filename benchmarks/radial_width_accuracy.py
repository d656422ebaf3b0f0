"""Bias of the radial width estimators and coverage of their jackknife intervals, on synthetic profiles.

Prints the two tables of ``docs/radial_widths.md``:

1. Bias: mean relative error (and its standard error) of each estimator over ``--realisations`` noisy
   profiles per case, against the known width of the noise-free continuous profile, for three
   bin-averaged profiles (1 mm bins, sigma = 10 mm): a Gaussian; a Gaussian on a 5 %, 4x wider halo;
   a Gaussian core with a 1/r cusp and a line of first collisions on the axis.
2. Coverage: the fraction of ``--runs`` synthetic runs of B batches whose 95 % jackknife interval
   (``radial_width_table``) covers the statistic of the noise-free binned profile.

    .venv/bin/python benchmarks/radial_width_accuracy.py            # about 8 minutes on 2 shared cores
    .venv/bin/python benchmarks/radial_width_accuracy.py --runs 50  # quicker look
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from scipy import stats

from mspsf.validate import radial
from mspsf.validate import radial_synthetic as syn
from mspsf.validate.jackknife import standard_error

SIGMA = 10.0
GAUSS_FWHM = 2.0 * math.sqrt(2.0 * math.log(2.0))
EDGES = np.arange(0.0, 241.0)  # 1 mm bins out to 6 halo widths
CUSP_AMPLITUDE, CUSP_CUT, LINE_POWER = 1.6, SIGMA / 4, 63.0
HALO_HEIGHT, HALO_SIGMA = 0.05, 4 * SIGMA


def _halo(r: float) -> float:
    return math.exp(-(r**2) / (2 * SIGMA**2)) + HALO_HEIGHT * math.exp(-(r**2) / (2 * HALO_SIGMA**2))


def cases() -> dict[str, tuple[np.ndarray, dict[str, float]]]:
    """Expected binned density and true widths (mm) per synthetic profile."""
    core = syn.binned_gaussian(EDGES, SIGMA)
    halo = core + syn.binned_gaussian(EDGES, HALO_SIGMA, HALO_HEIGHT)
    cusp = core + syn.binned_cusp(EDGES, CUSP_AMPLITUDE, CUSP_CUT) + syn.axial_line(EDGES, LINE_POWER)
    gauss_truth = {
        "fwhm": GAUSS_FWHM * SIGMA,
        "rms_radius": math.sqrt(2) * SIGMA,
        "r50": SIGMA * math.sqrt(-2 * math.log(0.5)),
        "r90": SIGMA * math.sqrt(-2 * math.log(0.1)),
    }
    return {
        "gaussian": (core, gauss_truth),
        "gaussian + 5 % halo (4 sigma)": (halo, {"fwhm": syn.fwhm_of(_halo, 5 * SIGMA)}),
        "gaussian + 1/r cusp + axial line": (cusp, {"fwhm": GAUSS_FWHM * SIGMA}),
    }


ESTIMATORS = {
    "fwhm_smooth (degree 2)": ("fwhm", lambda e, d: radial.fwhm_smooth(e, d)),
    "fwhm_smooth (degree 1)": ("fwhm", lambda e, d: radial.fwhm_smooth(e, d, degree=1)),
    "fwhm_smooth (degree 2, r_min = first edge)": ("fwhm", lambda e, d: radial.fwhm_smooth(e, d, r_min=e[1])),
    "fwhm_naive": ("fwhm", radial.fwhm_naive),
    "rms_radius": ("rms_radius", radial.second_moment_radius),
    "r50": ("r50", lambda e, d: radial.encircled_radius(e, d, 0.5)),
    "r90": ("r90", lambda e, d: radial.encircled_radius(e, d, 0.9)),
}


def bias_table(realisations: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    print("| profile | events | noise at r_half | estimator | noise-free error | mean error +- s.e. |")
    print("|---|---|---|---|---|---|")
    for name, (expected, truth) in cases().items():
        for events in (1e4, 1e5, 1e6):
            power = expected * np.pi * np.diff(EDGES**2)
            k_half = int(np.searchsorted(EDGES, truth["fwhm"] / 2)) - 1
            noise = 1 / math.sqrt(events * power[k_half] / power.sum())
            profiles = syn.noisy_batches(EDGES, expected, events, realisations, rng)
            for label, (key, estimator) in ESTIMATORS.items():
                if key not in truth:
                    continue
                exact = estimator(EDGES, expected).value / truth[key] - 1
                errors = np.array([estimator(EDGES, p).value for p in profiles]) / truth[key] - 1
                ok = np.isfinite(errors)
                mean, se = errors[ok].mean(), errors[ok].std(ddof=1) / math.sqrt(ok.sum())
                failed = f" ({(~ok).sum()} NaN)" if not ok.all() else ""
                print(
                    f"| {name} | {events:.0e} | {100 * noise:.2g} % | {label} | {100 * exact:+.3f} % "
                    f"| {100 * mean:+.3f} +- {100 * se:.3f} %{failed} |"
                )


def coverage_table(runs: int, events: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    names = tuple(radial.RADIAL_STATISTICS)
    print(f"\nCoverage of the 95 % jackknife-t interval, {runs} runs, {events:.0e} events per batch")
    print("| profile | B | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for name, (expected, _) in cases().items():
        truth = {n: f(EDGES, expected).value for n, f in radial.RADIAL_STATISTICS.items()}
        for batches in (8, 16):
            covered = {n: 0 for n in names}
            widths = {n: [] for n in names}
            for _ in range(runs):
                table = radial.radial_width_table(
                    EDGES, syn.noisy_batches(EDGES, expected, events, batches, rng)
                )
                for n, est in table.items():
                    covered[n] += bool(est.low <= truth[n] <= est.high)
                    widths[n].append(est.half_width / truth[n])
            cells = [f"{covered[n] / runs:.3f} (+-{100 * np.nanmedian(widths[n]):.2g} %)" for n in names]
            print(f"| {name} | {batches} | " + " | ".join(cells) + " |")


def _percentile_bootstrap(sample: np.ndarray, stat, rng: np.random.Generator) -> tuple[float, float]:
    """The 95 % percentile bootstrap over the batches (rows of ``sample``): each replicate is the statistic
    of the mean of a resample of the batches (``scipy.stats.bootstrap`` on the batch indices)."""
    result = stats.bootstrap(
        (np.arange(len(sample)),),
        lambda rows: stat(EDGES, sample[rows].mean(axis=0)).value,
        vectorized=False,
        n_resamples=500,
        method="percentile",
        rng=rng,
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def interval_methods_table(runs: int, events: float, batches: int, seed: int) -> None:
    """Coverage of the jackknife-t interval beside the percentile bootstrap and the per-batch s.e."""
    rng = np.random.default_rng(seed)
    names = ("rms_radius", "r50", "r90", "fwhm_smooth")
    print(f"\nInterval methods, B = {batches}, {runs} runs, {events:.0e} events per batch (95 %)")
    print("| profile | method | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for name, (expected, _) in cases().items():
        truth = {n: radial.RADIAL_STATISTICS[n](EDGES, expected).value for n in names}
        covered: dict[tuple[str, str], int] = {}
        for _ in range(runs):
            sample = syn.noisy_batches(EDGES, expected, events, batches, rng)
            jack = radial.radial_width_table(EDGES, sample, statistics=names)
            for n in names:
                stat = radial.RADIAL_STATISTICS[n]
                estimates = {
                    "jackknife-t": jack[n],
                    "standard error of per-batch values": standard_error(
                        sample, lambda m, stat=stat: stat(EDGES, m)
                    ),
                }
                intervals = {method: (est.low, est.high) for method, est in estimates.items()}
                if n != "fwhm_smooth":  # 500 core fits per run: too slow here
                    intervals["percentile bootstrap (500)"] = _percentile_bootstrap(sample, stat, rng)
                for method, (low, high) in intervals.items():
                    covered[method, n] = covered.get((method, n), 0) + bool(low <= truth[n] <= high)
        for method in ("jackknife-t", "percentile bootstrap (500)", "standard error of per-batch values"):
            cells = [f"{covered[method, n] / runs:.3f}" if (method, n) in covered else "-" for n in names]
            print(f"| {name} | {method} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--realisations", type=int, default=200, help="noisy profiles per bias case")
    parser.add_argument("--runs", type=int, default=200, help="synthetic runs per coverage case")
    parser.add_argument(
        "--events", type=float, nargs="+", default=[1e4, 1e5], help="events per batch in the coverage runs"
    )
    parser.add_argument("--seed", type=int, default=11)
    args = parser.parse_args()
    bias_table(args.realisations, args.seed)
    for i, events in enumerate(args.events):
        coverage_table(args.runs, events, args.seed + 1 + i)
    interval_methods_table(args.runs, min(args.events), 8, args.seed + 10)


if __name__ == "__main__":
    main()
