"""The width models (rms radii: mspsf.model.width_model; core FWHMs: mspsf.validate.core_width) against
the transport solution they represent.

References: the transport solver (:mod:`mspsf.model.transport`, checked in test_transport.py and against
the Monte Carlo in docs/transport.md), run here with ``TransportDiscretisation()`` (4 polar nodes per
panel, the forward peak's 5-8 above g = 0.9; not the finer grid ``for_medium`` picks below b = 0.2 /mm,
to keep the test cheap; the fit used 3 up to g = 0.9) at held-out media of the fit study (drawn at
random, not in the fit grid), the widths computed
as the Monte Carlo's are (:func:`mspsf.validate.radial_profiles.radial_profiles`,
:func:`mspsf.validate.radial.second_moment_radius`); and an analytic surface that the fit must
reproduce exactly. A coefficient changed on purpose, or the core model's halo 6 % wider, must fail the
5 % check.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mspsf.model import core_profile
from mspsf.model import width_model as wm
from mspsf.model.transport import TransportDiscretisation, forward_peak_nodes, transport_tallies
from mspsf.scene import HenyeyGreenstein, Medium
from mspsf.validate.core_width import QUANTITIES as CORE_QUANTITIES
from mspsf.validate.core_width import core_fwhm
from mspsf.validate.radial import RADIAL_STATISTICS, fit_smooth_core
from mspsf.validate.radial_profiles import radial_profiles

DISTANCES = np.array([30.0, 60.0, 90.0, 120.0, 150.0, 180.0])
R_EDGES = np.arange(0.0, 501.0)
HELD_OUT = ((0.1644, 0.8628), (0.4744, 0.5868))
"""Two media of the first held-out draw of studies/width_model_grid.py (b in 1/mm, g; its 3rd and 4th,
to 4 digits), not in the fit grid."""


def _transport_widths(b: float, g: float) -> dict[str, np.ndarray]:
    """rms radii and smooth-core FWHMs (mm) at DISTANCES of the 12 mm window-averaged transport
    profiles, per quantity of both models."""
    edges = np.arange(0.0, 185.0, 4.0)  # the Monte Carlo's x bins; those within 8 mm of a distance
    x_edges = edges[np.any(np.abs(edges[:, None] - DISTANCES[None, :]) <= 8.0, axis=1)]
    medium = Medium(0.0003, b, HenyeyGreenstein(g))
    disc = TransportDiscretisation(nodes=max(TransportDiscretisation.nodes, forward_peak_nodes(g)))
    t = transport_tallies(medium, 184.0, R_EDGES, x_edges, math.radians(5.0), disc)
    centres = 0.5 * (x_edges[1:] + x_edges[:-1])
    out = {}
    for name, tally in (("fluence", t.radial_fluence), ("events", t.radial_slice)):
        profiles = radial_profiles(tally, centres, DISTANCES, window=12.0)
        for stat, statistic in (("rms", "rms_radius"), ("fwhm", "fwhm_smooth")):
            out[f"{name}_{stat}"] = np.array(
                [RADIAL_STATISTICS[statistic](R_EDGES, p).value for p in profiles]
            )
    return out


@pytest.fixture(scope="module")
def transport_widths() -> list[dict[str, np.ndarray]]:
    return [_transport_widths(b, g) for b, g in HELD_OUT]


def _core_errors(
    widths: list[dict[str, np.ndarray]], media: tuple[tuple[float, float], ...] = HELD_OUT
) -> dict[str, float]:
    """Largest relative error of the core-FWHM model per quantity where the solver resolves a core;
    inf where the model finds none there."""
    out = {}
    for quantity in CORE_QUANTITIES:
        errors = []
        for (b, g), w in zip(media, widths, strict=True):
            model = np.array([core_fwhm(quantity, b, g, x) for x in DISTANCES])
            resolved = np.isfinite(w[quantity])
            errors.append(np.nan_to_num(np.abs(model[resolved] / w[quantity][resolved] - 1.0), nan=np.inf))
        out[quantity] = float(np.max(np.concatenate(errors)))
    return out


def _errors(widths: list[dict[str, np.ndarray]]) -> dict[str, float]:
    """Largest relative model error per quantity over the held-out media and distances."""
    return {
        q: max(
            float(np.max(np.abs(wm.width_model(q, b, g, DISTANCES) / w[q] - 1.0)))
            for (b, g), w in zip(HELD_OUT, widths, strict=True)
        )
        for q in wm.QUANTITIES
    }


def test_model_within_5_percent_of_transport_at_held_out_media(transport_widths) -> None:
    """Measured largest errors: fluence 1.6 %, events 2.7 % (both at the first medium, 30 mm); over the
    110 held-out media of the fit study 2.2 % and 4.0 % (docs/transport.md)."""
    errors = _errors(transport_widths)
    assert all(e <= 0.05 for e in errors.values()), errors


def test_a_wrong_coefficient_fails(transport_widths, monkeypatch) -> None:
    """The fluence's constant term raised by ln 1.06 and the events' table 6 % too high are caught
    (largest errors then 7.7 % and 8.9 %)."""
    wrong = list(wm.FLUENCE_COEFFICIENTS)
    wrong[0] += math.log(1.06)
    monkeypatch.setattr(wm, "FLUENCE_COEFFICIENTS", tuple(wrong))
    monkeypatch.setattr(wm, "EVENTS_TABLE", tuple(1.06 * v for v in wm.EVENTS_TABLE))
    errors = _errors(transport_widths)
    assert errors["fluence_rms"] > 0.05 and errors["events_rms"] > 0.05, errors


def test_core_fwhm_model_within_5_percent_of_transport_at_held_out_media(transport_widths) -> None:
    """Measured largest errors: fluence 0.2 %, events 0.6 %; over the 110 held-out media 642/642 and
    490/492 resolved FWHMs within 5 %, on a second draw 643/643 and 529/529 (docs/transport.md)."""
    errors = _core_errors(transport_widths)
    assert all(e <= 0.05 for e in errors.values()), errors


FORWARD_CORNER = (0.0140, 0.9124)
"""A medium of the first held-out draw (its 4 digits) where the table's corner matters: b < 0.02 /mm, g > 0.9,
narrow cores of 5-21 mm from 90 mm on."""


@pytest.mark.slow
def test_core_fwhm_model_holds_in_the_forward_corner() -> None:
    """The solver with the polar nodes the forward peak needs (5 per panel at g 0.91; about 20 s).
    Measured largest errors: fluence 0.7 %, events 0.6 %. The table built with 3 polar nodes per panel
    everywhere (before 2026-12-25) gave +32.7 % for the events' 6.1 mm core at 180 mm and fails here."""
    errors = _core_errors([_transport_widths(*FORWARD_CORNER)], (FORWARD_CORNER,))
    assert all(e <= 0.05 for e in errors.values()), errors


def test_a_wider_halo_fails_the_core_fwhm_model(transport_widths, monkeypatch) -> None:
    """The tabulated halo stretched by 6 % in r is caught (largest errors then 8.7 % and 10.9 %)."""
    monkeypatch.setattr(core_profile, "R_TABLE", 1.06 * core_profile.R_TABLE)
    errors = _core_errors(transport_widths)
    assert all(e > 0.05 for e in errors.values()), errors


def test_core_fit_settles_where_its_accelerated_window_steps_cycle() -> None:
    """The modelled fluence profile at b 0.010026, g 0.5321, 60 mm (a medium of the second held-out draw):
    the window's accelerated steps went round a cycle of nine and the fit failed ("did not settle in 50
    refits"), so the model had no core FWHM there; with plain steps after them it settles in 65 refits
    on 25.585 mm, 0.01 % from the transport solution's 25.583 mm for that medium (the 3-node grid solve
    of ``studies/width_model_grid.py``; the test allows 0.02 %)."""
    profile = core_profile.model_profile("radial_fluence", 0.010026013, 0.53210133, 60.0)
    fit = fit_smooth_core(R_EDGES, profile)
    assert fit.ok, fit.reason
    assert 2.0 * fit.r_half == pytest.approx(25.583, rel=2e-4)


def test_fit_reproduces_an_analytic_surface() -> None:
    """ln W = ln(0.1 x sqrt(b x (1 - g))) is linear in the normalised variables: the fit is exact."""
    rng = np.random.default_rng(3)
    b = np.exp(rng.uniform(math.log(0.01), 0.0, 200))
    g = rng.uniform(0.5, 0.95, 200)
    x = rng.uniform(30.0, 180.0, 200)
    truth = np.log(0.1 * x * np.sqrt(b * x * (1.0 - g)))
    coefficients = wm.fit_coefficients(b, g, x, truth)
    assert np.max(np.abs(wm.design_matrix(b, g, x) @ coefficients - truth)) < 1e-10


@pytest.mark.parametrize("args", [(0.005, 0.9, 60.0), (0.2, 0.97, 60.0), (0.2, 0.9, 200.0)])
def test_outside_the_domain_raises(args) -> None:
    with pytest.raises(ValueError, match="outside the width model's domain"):
        wm.width_model("fluence_rms", *args)
    with pytest.raises(ValueError, match="outside the width model's domain"):
        wm.width_model("events_rms", *args)


def test_unknown_quantity_raises() -> None:
    with pytest.raises(ValueError, match="quantity"):
        wm.width_model("fluence_fwhm", 0.2, 0.9, 60.0)
