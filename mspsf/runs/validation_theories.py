"""The validation report's theory columns: the paper's model, the SAA, diffusion and transport beside the MC.

Per b and check distance the Monte Carlo's scattered-fluence FWHM beside the paper's closed form, the SAA,
slab diffusion and transport (on its bins), and c_eff / c. See docs/small_angle.md, docs/transport.md.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import xarray as xr

from mspsf import model
from mspsf import validate as va
from mspsf.model.diffusion import diffusion_fwhm, transport_depth
from mspsf.model.transport import TransportDiscretisation
from mspsf.runs.transport_theory import transport_fwhm_for_dataset, unsolved_reason
from mspsf.store import Store
from mspsf.validate.small_angle import saa_table_for_dataset

__all__ = ["TABLE_DISCRETISATION", "section", "theory_rows", "theory_section"]

TABLE_DISCRETISATION = TransportDiscretisation()
"""The table's transport orders: the solver's base orders, not its choice for the medium."""


def theory_rows(
    config: Any,
    b: float,
    main: xr.Dataset,
    c_eff_over_c: va.Estimate,
    store: Store | None = None,
    discretisation: TransportDiscretisation | None = None,
) -> tuple[list[dict], str]:
    """The section's rows of one b (one per check distance) from its main run and the Monte Carlo's
    ``c_eff_over_c``, and why the transport column is empty, else ``""``; the solve is cached in ``store``."""
    distances = list(config.check_distances)
    medium = config.medium(b)
    fit_range = va.scene_fit_range(config.absorption + b, config.length)
    mc = va.widths_from_dataset(main, distances, variable="fluence_scattered", statistics=("fwhm",))
    saa = saa_table_for_dataset(main, distances, fit_range=fit_range)
    paper = model.spread_fwhm(distances, medium)
    length = json.loads(main.attrs["tank"])["length"]
    diffusion = diffusion_fwhm(medium, distances, length)
    unsolved = unsolved_reason(main, distances)
    if unsolved:
        transport = np.full(len(distances), np.nan)
        note = f"transport at b = {b:g} /mm not solved: {unsolved}"
    else:
        disc = TABLE_DISCRETISATION if discretisation is None else discretisation
        transport = transport_fwhm_for_dataset(main, distances, discretisation=disc, store=store)
        note = ""
    rows = [
        {
            "b [1/mm]": b,
            "x [mm]": x,
            "T = mu_t' x": float(transport_depth(medium, x)),
            "MC FWHM [mm]": float(mc["fwhm"].values[i]),
            "MC low": float(mc["fwhm_low"].values[i]),
            "MC high": float(mc["fwhm_high"].values[i]),
            "paper model": float(paper[i]),
            "SAA": float(saa["fwhm"].values[i]),
            "diffusion": float(diffusion[i]),
            "transport": float(transport[i]),
            "c_eff/c MC": c_eff_over_c.value if i == 0 else None,
            "c_eff/c SAA": float(saa["c_eff_over_c"].item()) if i == 0 else None,
        }
        for i, x in enumerate(distances)
    ]
    return rows, note


def section(rows: list[dict], notes: list[str]) -> dict[str, Any]:
    """The report section (a table for :func:`~mspsf.reports.html.write_report`) of every b's rows, notes."""
    return {
        "title": "Four theories beside the Monte Carlo: the paper's model, the SAA, diffusion and transport",
        "text": (
            "FWHM of the scattered fluence (mm; MC with its 95 % jackknife interval), the paper's "
            "closed form (2/3 factor, 8/b shift), the small-angle approximation averaged over the same "
            "bins and read with the same FWHM estimator, slab diffusion, and the transport equation solved "
            "deterministically for the beam in a laterally infinite slab, on the same bins with the same "
            "estimator (no noise; the tank's walls left out); T is the depth in transport mean free paths "
            "(the SAA holds for forward media up to T of about 2, diffusion beyond about 3.5). c_eff / c "
            "over the validation's range. See docs/small_angle.md and docs/transport.md."
            + "".join(f" {note}." for note in notes if note)
        ),
        "columns": list(rows[0]) if rows else [],
        "rows": rows,
    }


def theory_section(
    config: Any,
    runs: dict,
    measured: dict[str, va.Estimate],
    store: Store | None = None,
    discretisation: TransportDiscretisation | None = None,
) -> dict[str, Any]:
    """:func:`section` of :func:`theory_rows` for every b; ``runs`` keyed ``("main", b, max_angle)``."""
    pieces = [
        theory_rows(
            config,
            b,
            runs[("main", b, config.max_angle)],
            measured.get(va.quantity_name("c_eff_over_c", b=b), va.Estimate.failed("not measured")),
            store,
            discretisation,
        )
        for b in config.scatterings
    ]
    return section([row for rows, _ in pieces for row in rows], [note for _, note in pieces])
