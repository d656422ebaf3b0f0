"""Fit the SAA / diffusion switch depth on part of a stored sweep and judge it on held-out media.

``python -m mspsf.runs.width_regimes reports/sweep-b_g/sweep.nc [--train-g 0.5 0.9]`` reads a sweep
dataset (:mod:`mspsf.runs.sweep`), fits the switch depth of
:func:`mspsf.validate.width_regimes.regime_fwhm` on the resolved scattered-fluence FWHMs of the
training media (default: g = 0.5 and 0.9; with ``--train-b``, those b values instead) and prints,
as a markdown table, every resolved point with the Monte Carlo FWHM and interval, the errors of the
paper's model, the SAA, diffusion and the combined width, and whether the point was held out.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import xarray as xr

from mspsf.validate.width_regimes import GOOD_ERROR, fit_switch_depth, regime_fwhm, resolved

__all__ = ["main", "regime_table"]


def _flat(ds: xr.Dataset, name: str) -> np.ndarray:
    return ds[name].transpose("b", "g", "distance").values.ravel()


def regime_table(ds: xr.Dataset, *, train_g: list[float] | None = None, train_b: list[float] | None = None):
    """(fit, markdown lines, held-out summary) for a (b, g, distance) sweep dataset."""
    if (train_g is None) == (train_b is None):
        raise ValueError("give exactly one of train_g or train_b (the training media)")
    b, g, s = xr.broadcast(ds["b"], ds["g"], ds["distance"])
    b, g, s = (a.transpose("b", "g", "distance").values.ravel() for a in (b, g, s))
    mc, low, high = (
        _flat(ds, n) for n in ("fwhm_scattered_mc", "fwhm_scattered_mc_low", "fwhm_scattered_mc_high")
    )
    saa, diff, depth = (_flat(ds, n) for n in ("fwhm_saa", "fwhm_diffusion", "transport_depth"))
    paper = _flat(ds, "fwhm_scattered_rel_error")
    ok = resolved(mc, low, high, float(ds.attrs.get("dz_mm", 1.0)))
    train = np.isin(g, train_g) if train_g is not None else np.isin(b, train_b)
    fit = fit_switch_depth(mc[ok & train], saa[ok & train], diff[ok & train], depth[ok & train])
    combined = regime_fwhm(saa, diff, depth, fit.switch)

    def err(pred):
        with np.errstate(invalid="ignore", divide="ignore"):
            return (mc - pred) / mc

    def pct(v):
        return "n/a" if not np.isfinite(v) else f"{100 * v:+.0f} %"

    lines = [
        "| b [1/mm] | g | S [mm] | T | MC FWHM [95 %] (mm) | paper | SAA | diffusion | combined | set |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    e_saa, e_diff, e_comb = err(saa), err(diff), err(combined)
    for i in np.flatnonzero(ok):
        lines.append(
            f"| {b[i]:g} | {g[i]:g} | {s[i]:g} | {depth[i]:.2f} | "
            f"{mc[i]:.1f} [{low[i]:.1f}, {high[i]:.1f}] | "
            f"{pct(paper[i])} | {pct(e_saa[i])} | {pct(e_diff[i])} | {pct(e_comb[i])} | "
            f"{'fit' if train[i] else 'held out'} |"
        )
    held = ok & ~train
    good = np.abs(e_comb[held]) < GOOD_ERROR
    summary = (
        f"switch depth T* = {fit.switch:.3g} (any value in [{fit.low:.3g}, {fit.high:.3g}) fits equally); "
        f"training: {fit.n_good} of {fit.n_points} resolved points within {GOOD_ERROR:.0%}; held out: "
        f"{int(good.sum())} of {int(held.sum())} within {GOOD_ERROR:.0%}, max |error| "
        f"{np.nanmax(np.abs(e_comb[held])):.0%}"
    )
    return fit, lines, summary


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m mspsf.runs.width_regimes", description=__doc__.split("\n")[0]
    )
    parser.add_argument("sweep", help="sweep dataset (sweep.nc)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--train-g", type=float, nargs="+", default=None)
    which.add_argument("--train-b", type=float, nargs="+", default=None)
    args = parser.parse_args(argv)
    train_g = args.train_g if args.train_g or args.train_b else [0.5, 0.9]
    try:
        ds = xr.open_dataset(args.sweep, engine="h5netcdf").load()
        _, lines, summary = regime_table(
            ds, train_g=train_g if not args.train_b else None, train_b=args.train_b
        )
    except (ValueError, KeyError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print("\n".join(lines))
    print()
    print(summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
