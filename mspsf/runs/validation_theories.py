"""The validation report's theory columns: the paper's model, the SAA, diffusion and transport beside the MC.

One function, :func:`theory_section`, turns the validation's main runs into a report section (the
dict :func:`mspsf.reports.html.write_report` draws as a table): per b and check distance the Monte
Carlo's scattered-fluence FWHM with its 95 % jackknife interval, the paper's closed form
(:func:`mspsf.model.spread_fwhm`), the small-angle approximation read on the same bins
(:func:`mspsf.validate.small_angle.saa_table_for_dataset`), slab diffusion
(:func:`mspsf.model.diffusion.diffusion_fwhm`) and the transport equation solved for the laterally
infinite slab on the same bins (:func:`mspsf.runs.transport_theory.transport_fwhm_for_dataset`, one
solve per b, cached in the store when given), and c_eff / c of the Monte Carlo and the SAA over the
validation's own range. See docs/small_angle.md and docs/transport.md.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from mspsf import model
from mspsf import validate as va
from mspsf.model.diffusion import diffusion_fwhm, transport_depth
from mspsf.model.transport import TransportDiscretisation
from mspsf.runs.transport_theory import transport_fwhm_for_dataset, unsolved_reason
from mspsf.store import Store
from mspsf.validate.small_angle import saa_table_for_dataset

__all__ = ["theory_section"]


def theory_section(
    config: Any,
    runs: dict,
    measured: dict[str, va.Estimate],
    store: Store | None = None,
    discretisation: TransportDiscretisation | None = None,
) -> dict[str, Any]:
    """Report section: FWHM of the scattered fluence by the four theories against the Monte Carlo.

    ``config`` is the run's :class:`~mspsf.runs.validation.ValidationConfig`, ``runs`` its datasets
    keyed ``("main", b, max_angle)``, ``measured`` its checked quantities (for the MC's c_eff / c);
    the transport solutions are stored in ``store`` when given (one solve per b, about 10 s each),
    with the solver's default orders unless ``discretisation`` is given.
    """
    rows = []
    notes: list[str] = []
    distances = list(config.check_distances)
    for b in config.scatterings:
        ds = runs[("main", b, config.max_angle)]
        medium = config.medium(b)
        fit_range = va.scene_fit_range(config.absorption + b, config.length)
        mc = va.widths_from_dataset(ds, distances, variable="fluence_scattered", statistics=("fwhm",))
        saa = saa_table_for_dataset(ds, distances, fit_range=fit_range)
        paper = model.spread_fwhm(distances, medium)
        length = json.loads(ds.attrs["tank"])["length"]
        diffusion = diffusion_fwhm(medium, distances, length)
        unsolved = unsolved_reason(ds, distances)
        if unsolved:
            transport = np.full(len(distances), np.nan)
            notes.append(f"transport at b = {b:g} /mm not solved: {unsolved}")
        else:
            transport = transport_fwhm_for_dataset(ds, distances, discretisation=discretisation, store=store)
        ratio = measured.get(va.quantity_name("c_eff_over_c", b=b), va.Estimate.failed("not measured"))
        for i, x in enumerate(distances):
            rows.append(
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
                    "c_eff/c MC": ratio.value if i == 0 else None,
                    "c_eff/c SAA": float(saa["c_eff_over_c"].item()) if i == 0 else None,
                }
            )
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
            + "".join(f" {note}." for note in notes)
        ),
        "columns": list(rows[0]) if rows else [],
        "rows": rows,
    }
