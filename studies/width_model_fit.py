"""Fit the width model (mspsf.model.width_model) to the transport grid and check it (docs/transport.md).

    MSPSF_STORE=studies/store OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python studies/width_model_fit.py

1. Fits the fluence's rms coefficients on the ``fit`` media of ``studies/width_model_grid.py`` (run it
   first), takes the events' rms table from them, and prints both as Python literals for
   :mod:`mspsf.model.width_model`.
2. Checks the model so made (not the module's literals) on the ``held_out`` media (``--held-out
   held_out_2``: the second draw): the largest relative error and how many widths lie within 5 %, per
   quantity; and the same for the core FWHMs with response surfaces of degree 4 and 5 and with the
   table (all fail).
3. ``--mc``: against the Monte Carlo's resolved widths of the cross-check media
   (``studies/transport_media.py``, ``--photons``, default 1e8, from the store): each width within its
   95 % jackknife interval widened by 5 % (``[0.95 low, 1.05 high]``).
4. ``--paper``: the paper's form ``FWHM = 2.35482 sqrt(k w1^2(S - s0/b))`` (eq. 1, raw) fitted to the
   transport solution's core FWHM of the filtered events at every 4 mm bin from 10/b to 174 mm
   (:func:`mspsf.validate.shift_factor.fit_shift_factor`, 3 % relative weights as in the validation)
   for the validation's b at g = 0.9, with the rms relative residual of the fit.

Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from width_model_grid import DISTANCES, HELD_OUT_SEEDS, STATISTICS, load

from mspsf.model import width_model as wm
from mspsf.model.width_model import fit_coefficients, width_model

TOLERANCE = 0.05
WHAT = {"fluence_rms": 0, "events_rms": 1}
"""Each model quantity's tally (index into VARIABLES)."""
RMS = STATISTICS.index("rms_radius")
FWHM = STATISTICS.index("fwhm_smooth")


def flat(media: np.ndarray, values: np.ndarray):
    """(b, g, x) flattened over media and distances, and ``values`` (n, d) flattened alike."""
    b = np.repeat(media[:, 0], len(DISTANCES))
    g = np.repeat(media[:, 1], len(DISTANCES))
    x = np.tile(np.asarray(DISTANCES), media.shape[0])
    return b, g, x, values.reshape(-1)


def report(label: str, name: str, b, g, x, rel) -> None:
    """One line: how many relative errors lie within 5 %, their rms and the worst."""
    keep = np.isfinite(rel)
    rel, b, g, x = rel[keep], b[keep], g[keep], x[keep]
    worst = int(np.argmax(np.abs(rel)))
    bad_media = len({(bb, gg) for bb, gg, r in zip(b, g, rel, strict=True) if abs(r) > TOLERANCE})
    print(
        f"{label:>8} {name:<13}: {rel.size} widths ({(~keep).sum()} not compared: unresolved), within 5 %: "
        f"{int(np.sum(np.abs(rel) <= TOLERANCE))}/{rel.size}, media with a width beyond: {bad_media}; "
        f"rms {100 * np.sqrt(np.mean(rel**2)):.2f} %, worst {100 * rel[worst]:+.2f} % at b {b[worst]:.4f} "
        f"g {g[worst]:.3f} x {x[worst]:.0f}"
    )


def fit_all(held_out: str = "held_out") -> None:
    """The fluence's coefficients and the events' table from the fit set; the fit and held-out errors;
    the FWHMs' failed attempts; prints the literals for mspsf.model.width_model."""
    fit_media, fit_widths = load("fit")
    held_media, held_widths = load(held_out)
    print(
        f"fit set: {fit_media.shape[0]} media; held-out: {held_media.shape[0]} media; distances {DISTANCES}"
    )
    b, g, x, w = flat(fit_media, fit_widths[:, 0, RMS])
    wm.FLUENCE_COEFFICIENTS = tuple(float(c) for c in fit_coefficients(b, g, x, np.log(w / x)))
    wm.EVENTS_TABLE = tuple(float(v) for v in fit_widths[:, 1, RMS].ravel())
    sets = [("fit", fit_media, fit_widths)] + [("held-out", held_media, held_widths)] * (held_media.size > 0)
    for label, media, widths in sets:
        for quantity, tally in WHAT.items():
            b, g, x, w = flat(media, widths[:, tally, RMS])
            report(label, quantity, b, g, x, width_model(quantity, b, g, x) / w - 1.0)
    for tally, name in ((0, "fluence_fwhm"), (1, "events_fwhm")) if held_media.size else ():
        for degree in (4, 5):
            b, g, x, w = flat(fit_media, fit_widths[:, tally, FWHM])
            c = fit_coefficients(b, g, x, np.log(w / x), degree)
            b, g, x, w = flat(held_media, held_widths[:, tally, FWHM])
            model = x * np.exp(wm.design_matrix(b, g, x, degree) @ c)
            report("held-out", f"{name} surface {degree}", b, g, x, model / w - 1.0)
        table = fit_widths[:, tally, FWHM].reshape(len(wm.TABLE_B), len(wm.TABLE_G), len(DISTANCES))[:, ::-1]
        axes = (np.log(wm.TABLE_B), np.log(1.0 - np.asarray(wm.TABLE_G))[::-1], np.log(DISTANCES))
        interp = RegularGridInterpolator(axes, np.log(table / np.asarray(DISTANCES)), method="linear")
        b, g, x, w = flat(held_media, held_widths[:, tally, FWHM])
        model = x * np.exp(interp(np.stack([np.log(b), np.log(1.0 - g), np.log(x)], axis=-1)))
        report("held-out", f"{name} table (linear; NaN next to an unresolved node)", b, g, x, model / w - 1.0)
    print("FLUENCE_COEFFICIENTS = (" + ", ".join(f"{v:.8g}" for v in wm.FLUENCE_COEFFICIENTS) + ")")
    print("EVENTS_TABLE = (" + ", ".join(f"{v:.6g}" for v in wm.EVENTS_TABLE) + ")")


def against_mc(
    models: dict[str, tuple[str, str, Callable[[float, float, float], float]]], photons: int
) -> None:
    """Model widths against the Monte Carlo's of the cross-check media (95 % jackknife intervals):
    ``models`` maps a name to (tally, statistic, model(b, g, x) in mm); each resolved width counts as
    inside when the model lies in ``[0.95 low, 1.05 high]``."""
    from transport_crosscheck import window_columns
    from transport_media import MEDIA, mc_dataset

    from mspsf.validate.radial import radial_width_table
    from mspsf.validate.radial_profiles import radial_profiles

    total = inside = 0
    for name, medium in MEDIA.items():
        ds = mc_dataset(medium, photons)
        x = ds["x"].values
        sub = window_columns(x, DISTANCES)
        nr = round(500.0 / float(ds.attrs["dr_mm"]))
        r_edges = np.arange(nr + 1) * float(ds.attrs["dr_mm"])
        g = medium.phase.g
        for quantity, (variable, statistic, model_of) in models.items():
            mc = ds[variable].transpose("batch", "order", "r", "x").values[:, :, :nr, sub]
            profiles = radial_profiles(mc, x[sub], DISTANCES, orders="scattered")
            cells = []
            for i, d in enumerate(DISTANCES):
                est = radial_width_table(r_edges, profiles[:, i], statistics=(statistic,))[statistic]
                model = model_of(medium.scattering, g, d)
                if not np.isfinite(est.value):
                    cells.append(f"{d:.0f}: unresolved (model {model:.2f})")
                    continue
                ok = (1 - TOLERANCE) * est.low <= model <= (1 + TOLERANCE) * est.high
                total += 1
                inside += ok
                cells.append(
                    f"{d:.0f}: {model:.2f} vs {est.value:.2f} [{est.low:.2f}, {est.high:.2f}] "
                    f"({model / est.value - 1:+.1%}, {'ok' if ok else 'OUT'})"
                )
            print(f"{name:<13} {quantity:<13} " + "; ".join(cells))
    print(f"{photons:.3g} photons: widths with the model inside [0.95 low, 1.05 high]: {inside}/{total}")


def paper_form(bs=(0.1, 0.2, 0.4611)) -> None:
    """s0 and k of the paper's form fitted to the transport solution's event FWHM (every 4 mm bin)."""
    from transport_media import ABSORPTION, DX, LENGTH, MAX_ANGLE

    from mspsf.model.phase_moments import mean_square_angle
    from mspsf.model.transport import transport_tallies
    from mspsf.scene import HenyeyGreenstein, Medium
    from mspsf.validate.radial import RADIAL_STATISTICS
    from mspsf.validate.shift_factor import fit_shift_factor, raw_spread_variance

    phase = HenyeyGreenstein(0.9)
    theta2 = mean_square_angle(phase)
    r_edges = np.arange(0.0, 501.0)
    x_edges = np.arange(0.0, LENGTH + DX / 2, DX)
    centres = 0.5 * (x_edges[1:] + x_edges[:-1])
    for b in bs:
        t = transport_tallies(Medium(ABSORPTION, b, phase), LENGTH, r_edges, x_edges, math.radians(MAX_ANGLE))
        fwhm = np.array(
            [
                RADIAL_STATISTICS["fwhm_smooth"](r_edges, t.radial_slice[1][:, j]).value
                for j in range(centres.size)
            ]
        )
        keep = (centres <= 174.0) & np.isfinite(fwhm)
        dist, curve = centres[keep], fwhm[keep]
        w1 = raw_spread_variance(ABSORPTION, b, theta2)
        fit = fit_shift_factor(dist, curve, 0.03 * curve, scattering=b, w1_squared=w1)
        residual = 100 * np.sqrt(np.nanmean((fit_curve(fit, dist, b, theta2) / curve - 1) ** 2))
        print(
            f"b {b}: s0 {fit.s0.value:.2f} [{fit.s0.low:.2f}, {fit.s0.high:.2f}] mfp, "
            f"k {fit.k.value:.3f} [{fit.k.low:.3f}, {fit.k.high:.3f}] over {fit.fit_range[0]:.0f}-"
            f"{fit.fit_range[1]:.0f} mm ({fit.n_points} points), chi2/dof {fit.chi2 / max(fit.dof, 1):.2f}, "
            f"rms relative residual {residual:.1f} %"
        )


def fit_curve(fit, distance: np.ndarray, b: float, theta2: float) -> np.ndarray:
    """The fitted paper's form at ``distance`` (mm), over the fit's range (NaN outside)."""
    from transport_media import ABSORPTION

    from mspsf.validate.shift_factor import fwhm_model, raw_spread_variance

    inside = (distance >= fit.fit_range[0]) & (distance <= fit.fit_range[1])
    values = fwhm_model(
        distance,
        fit.s0.value,
        fit.k.value,
        scattering=b,
        w1_squared=raw_spread_variance(ABSORPTION, b, theta2),
    )
    return np.where(inside, values, np.nan)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mc", action="store_true", help="also against the cross-check's Monte Carlo")
    parser.add_argument("--photons", type=float, default=1e8, help="the Monte Carlo's photons (--mc)")
    parser.add_argument("--paper", action="store_true", help="also refit the paper's s0 and k")
    parser.add_argument(
        "--held-out", choices=tuple(HELD_OUT_SEEDS), default="held_out", help="the held-out draw checked"
    )
    args = parser.parse_args()
    fit_all(args.held_out)
    if args.mc:
        variables = ("radial_fluence", "radial_slice")
        against_mc(
            {
                q: (variables[t], "rms_radius", lambda b, g, x, q=q: float(width_model(q, b, g, x)))
                for q, t in WHAT.items()
            },
            int(args.photons),
        )
    if args.paper:
        paper_form()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
