"""Where each theory holds against the transport solution, over many more media than the Monte Carlo.

``python -m mspsf.runs.transport_sweep examples/sweep_b_g.toml --b 0.01 1 13 --g 0.5 0.95 10`` takes a
sweep file's tank, filter, tally bins and distances (:mod:`mspsf.runs.sweep_spec`) and, on a dense
(b, g) grid (log-spaced in b, linear in g), solves the transport equation once per medium
(:mod:`mspsf.runs.transport_theory`, stored in the store, kind ``transport``) and reads it like the
Monte Carlo: the FWHM of the scattered fluence and of the slice tally (the paper's estimator) on the
same laser-plane bins with the same estimator. Beside it, as in the Monte Carlo sweep
(:mod:`mspsf.runs.sweep`): the paper's closed form (:func:`mspsf.model.spread_fwhm`) against both
FWHMs, the SAA on the same bins and slab diffusion against the scattered fluence, and their blend
(:func:`mspsf.validate.width_regimes.regime_fwhm`) with the switch depth fitted on the media with g in
``--train-g`` and judged on the rest. Writes ``transport_sweep.nc`` and ``sweep_transport_theories.png``
into ``--out``. Each medium costs one solve (about 10-15 s on the 2 shared cores). Lengths in mm,
coefficients in 1/mm.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import xarray as xr

from mspsf import cli_checks, model
from mspsf.model.diffusion import diffusion_fwhm, transport_depth
from mspsf.model.transport import TransportDiscretisation
from mspsf.runs.sweep_spec import SweepPoint, SweepSpec, load_sweep
from mspsf.runs.transport_theory import plane_fwhm, plane_tallies
from mspsf.store import Store
from mspsf.validate.profiles import PlaneBins
from mspsf.validate.small_angle import relative_error, saa_table
from mspsf.validate.width_regimes import GOOD_ERROR, fit_switch_depth, regime_fwhm, resolved

__all__ = ["THEORIES", "holding_table", "main", "transport_point", "transport_sweep"]

THEORIES = {
    "paper (slice)": ("fwhm_model", "fwhm_transport"),
    "paper (scattered)": ("fwhm_model", "fwhm_scattered_transport"),
    "SAA": ("fwhm_saa", "fwhm_scattered_transport"),
    "diffusion": ("fwhm_diffusion", "fwhm_scattered_transport"),
    "blend": ("fwhm_blend", "fwhm_scattered_transport"),
}
"""Per theory: (its FWHM variable, the transport FWHM it is judged against)."""


def transport_point(
    spec: SweepSpec,
    b: float,
    g: float,
    store: Store | None = None,
    discretisation: TransportDiscretisation | None = None,
) -> xr.Dataset:
    """The transport FWHMs and the theories' at ``spec``'s distances for one medium (b 1/mm, HG g);
    ``discretisation`` defaults to the solver's choice for the medium."""
    point = SweepPoint((0,), {**spec.fixed, "b": float(b), "g": float(g)})
    run = spec.run_spec(point)
    tank, grid = run.tank, run.grid.resolve(run.tank)
    medium = tank.medium
    distances = np.asarray(spec.distances, dtype=np.float64)
    max_angle = None if spec.max_angle is None else np.radians(spec.max_angle)
    bins = PlaneBins(grid.x, grid.z, grid.dy, grid.axis_radius)
    plane = plane_tallies(tank, max_angle, bins, distances, discretisation=discretisation, store=store)
    widths = {name: plane_fwhm(plane, distances, name) for name in ("slice", "fluence_scattered")}
    saa = saa_table(medium, bins, distances, fit_range=None)
    d = ("distance",)
    return xr.Dataset(
        {
            "fwhm_transport": (d, widths["slice"], {"units": "mm"}),
            "fwhm_scattered_transport": (d, widths["fluence_scattered"], {"units": "mm"}),
            "fwhm_model": (d, model.spread_fwhm(distances, medium), {"units": "mm"}),
            "fwhm_saa": (d, saa["fwhm"].values, {"units": "mm"}),
            "fwhm_diffusion": (d, diffusion_fwhm(medium, distances, tank.length), {"units": "mm"}),
            "transport_depth": (d, transport_depth(medium, distances), {"units": "1"}),
        },
        coords={"distance": ("distance", distances, {"units": "mm"})},
    )


def transport_sweep(
    spec: SweepSpec,
    b: np.ndarray,
    g: np.ndarray,
    *,
    train_g: tuple[float, ...] = (0.5, 0.9),
    store: Store | None = None,
    discretisation: TransportDiscretisation | None = None,
    progress: bool = False,
) -> xr.Dataset:
    """:func:`transport_point` over the (b, g) grid, the blend and every theory's relative error.

    The blend's switch depth is fitted (:func:`~mspsf.validate.width_regimes.fit_switch_depth`) on the
    media whose g is within 1e-9 of one of ``train_g``; ``held_out`` marks the others. The errors
    ``<theory>_error`` are ``(transport - theory) / transport``, the Monte Carlo sweep's convention,
    NaN where the transport FWHM spans fewer than 3 z bins (set by the binning: the once-scattered
    spike of the thinnest media, as the Monte Carlo sweep's ``resolved``).
    """
    points = []
    for bi in b:
        row = []
        for gi in g:
            start = time.perf_counter()
            row.append(transport_point(spec, float(bi), float(gi), store, discretisation))
            if progress:
                print(
                    f"b {bi:.4g} g {gi:.3g}: {time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True
                )
        points.append(xr.concat(row, dim="g"))
    ds = xr.concat(points, dim="b").assign_coords(
        b=("b", np.asarray(b, dtype=np.float64), {"units": "1/mm"}), g=("g", np.asarray(g, dtype=np.float64))
    )
    train = np.any(np.abs(ds["g"].values[:, None] - np.asarray(train_g)[None, :]) < 1e-9, axis=1)
    train_all = np.broadcast_to(train[None, :, None], ds["fwhm_scattered_transport"].shape)
    values = {
        n: ds[n].values for n in ("fwhm_scattered_transport", "fwhm_saa", "fwhm_diffusion", "transport_depth")
    }
    transport = values["fwhm_scattered_transport"]
    usable = train_all & resolved(transport, transport, transport, float(spec.tally["dz"]))
    fit = fit_switch_depth(*(values[n][usable] for n in values))
    ds["fwhm_blend"] = (
        ds["fwhm_saa"].dims,
        regime_fwhm(values["fwhm_saa"], values["fwhm_diffusion"], values["transport_depth"], fit.switch),
        {"units": "mm", "switch_depth": fit.switch},
    )
    dz = float(spec.tally["dz"])
    for theory, (name, against) in THEORIES.items():
        reference = ds[against].values
        ok = resolved(reference, reference, reference, dz)
        ds[f"{_slug(theory)}_error"] = (
            ds[name].dims,
            np.where(ok, relative_error(reference, ds[name].values), np.nan),
            {"units": "1", "theory": theory, "judged": "held out" if theory == "blend" else "all"},
        )
    ds["held_out"] = ("g", ~train)
    ds.attrs.update(
        sweep=spec.name,
        switch_depth=fit.switch,
        switch_depth_range=f"[{fit.low:.4g}, {fit.high:.4g})",
        good_error=GOOD_ERROR,
        max_angle_deg="none" if spec.max_angle is None else spec.max_angle,
        **{k: v for k, v in spec.fixed.items() if k not in ("b", "g", "photons")},
    )
    return ds


def _slug(theory: str) -> str:
    """``"paper (slice)"`` -> ``"paper_slice"``: the error variable's stem."""
    return theory.replace(" (", "_").replace(")", "").lower()


def holding_table(ds: xr.Dataset) -> list[str]:
    """Markdown lines: per theory and distance, in how many media (held out, for the blend) it is
    within GOOD_ERROR of the transport solution."""
    lines = ["| theory | S [mm] | within 10 % | media |", "| --- | --- | --- | --- |"]
    held = np.broadcast_to(ds["held_out"].values[None, :], (ds.sizes["b"], ds.sizes["g"]))
    for theory in THEORIES:
        error = ds[f"{_slug(theory)}_error"]
        for distance in ds["distance"].values:
            e = error.sel(distance=distance).transpose("b", "g").values
            cells = held if theory == "blend" else np.ones_like(held)
            good = (np.abs(e) < GOOD_ERROR) & cells
            n = int(np.isfinite(e)[cells].sum())
            judged = error.attrs["judged"]
            lines.append(f"| {theory} | {distance:g} | {int(good.sum())} of {n} | {judged} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m mspsf.runs.transport_sweep", description=__doc__.split("\n")[0]
    )
    parser.add_argument("sweep", help="sweep file (its tank, filter, tally bins and distances)")
    parser.add_argument("--b", type=float, nargs=3, default=[0.01, 1.0, 13], metavar=("LOW", "HIGH", "N"))
    parser.add_argument("--g", type=float, nargs=3, default=[0.5, 0.95, 10], metavar=("LOW", "HIGH", "N"))
    parser.add_argument("--train-g", type=float, nargs="+", default=[0.5, 0.9])
    parser.add_argument(
        "--nodes",
        type=int,
        default=None,
        help="polar nodes per panel for every medium (default: chosen per medium by the solver)",
    )
    parser.add_argument("--store", default=None, help="result cache folder (default $MSPSF_STORE or ./store)")
    parser.add_argument("--out", default=None, help="output folder (default reports/sweep-<name>-transport)")
    args = parser.parse_args(argv)
    from mspsf.reports.sweep_figures import figure_transport_maps

    spec = load_sweep(args.sweep)
    b = np.geomspace(args.b[0], args.b[1], int(args.b[2]))
    g = np.linspace(args.g[0], args.g[1], int(args.g[2]))
    g = np.unique(np.round(np.concatenate([g, args.train_g]), 6))
    store = Store(cli_checks.store_folder(args.store))
    disc = None if args.nodes is None else TransportDiscretisation(nodes=args.nodes)
    ds = transport_sweep(
        spec, b, g, train_g=tuple(args.train_g), store=store, discretisation=disc, progress=True
    )
    out = Path(args.out or f"reports/sweep-{spec.name}-transport")
    out.mkdir(parents=True, exist_ok=True)
    ds.attrs["discretisation"] = (
        "chosen per medium (TransportDiscretisation.for_medium)" if disc is None else repr(disc)
    )
    ds.to_netcdf(out / "transport_sweep.nc", engine="h5netcdf")
    figure_transport_maps(ds).savefig(out / "sweep_transport_theories.png", dpi=120)
    print("\n".join(holding_table(ds)))
    switch, interval = ds.attrs["switch_depth"], ds.attrs["switch_depth_range"]
    print(f"\nblend switch depth T* = {switch:.3g} {interval}, fitted on g in {args.train_g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
