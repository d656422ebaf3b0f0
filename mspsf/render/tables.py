"""Host-side tables of the closed-form model for the render kernels (numpy, float64 -> float32).

The kernels never evaluate the model's formulas themselves: they interpolate tables filled here
by calling :mod:`mspsf.model` (looked up at call time as ``model.<function>``, so the tables always
come from the model package):

- the width factor ``F(ell) = sqrt(w_opt^2(ell)) / ell`` with ``w_opt^2`` from
  :func:`mspsf.model.spread_variance_optical_coefficients` (eq. 18, mean free paths^2). Along a
  path of length ``S`` (mm) with ``ell`` scattering lengths the mean scattering coefficient is
  ``ell / S``, so the physical width is ``w = w_opt / (ell / S) = S F(ell)`` (mm);
- ``P_MS(ell, theta)`` from :func:`mspsf.model.ms_phase` (Tessendorf-Wasson, normalised by
  :func:`mspsf.model.ms_phase_norm` inside it), on a grid in ``log ell`` and ``sqrt(theta / pi)``;
- or, with ``angular = "poisson"``, the distribution of the direction after a Poisson number of
  events with mean ``ell``, conditioned on at least one: for Henyey-Greenstein the Legendre moments
  multiply (``g^l`` per event), so its moments are ``(e^{-ell (1 - g^l)} - e^{-ell}) / (1 - e^{-ell})``,
  summed with :func:`numpy.polynomial.legendre.legvander` (exact in an unbounded medium; the
  Tessendorf-Wasson form is its small-angle scaling and is 1.5-4x lower at 90-105 degrees for
  ``ell`` = 1-10);
- or, with ``angular = "collimated"``, ``HG(theta)`` in every row: the light arrives along the light's
  own direction and the event at the sample is its only turn;
- the curvature constant ``alpha = 1 / (2 <theta^2>)`` with :func:`mspsf.model.mean_square_angle`
  (docs/renderer.md; the paper gives the small-angle ``1 / (4 (1 - g))`` as equal, which holds only
  at small angles).

``ell`` grids are logarithmic from ``ELL_MIN`` to ``ELL_MAX``; kernels clamp to that range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mspsf import model
from mspsf.scene import Medium

__all__ = ["ELL_MAX", "ELL_MIN", "ModelTables", "model_tables"]

ELL_MIN = 1e-6
ELL_MAX = 1e6
N_ELL = 241  # 20 points per decade
N_THETA = 257  # in u = sqrt(theta / pi): resolves the HG g = 0.9 forward peak (width ~ 0.1 rad)
N_LEGENDRE = 768  # Legendre terms of the Poisson table: g^l < 1e-35 at l = 767 for g = 0.9


@dataclass(frozen=True)
class ModelTables:
    """The tables one medium needs (see the module docstring)."""

    log_ell: np.ndarray  # (N_ELL,) natural log of ell
    width_factor: np.ndarray  # (N_ELL,) F(ell) = w_opt(ell) / ell, dimensionless
    u_theta: np.ndarray  # (N_THETA,) sqrt(theta / pi)
    ms_phase: np.ndarray  # (N_ELL, N_THETA) P_MS per sr
    alpha: float  # 1 / (2 <theta^2>)
    theta2: float  # <theta^2>, rad^2

    def width(self, ell: np.ndarray, S: np.ndarray) -> np.ndarray:
        """Host version of the kernels' lookup: ``w = S F(ell)`` in mm (for tests)."""
        x = np.log(np.clip(ell, ELL_MIN, ELL_MAX))
        return np.asarray(S) * np.interp(x, self.log_ell, self.width_factor)


def poisson_phase(ell: np.ndarray, theta: np.ndarray, g: float, corner: bool = False) -> np.ndarray:
    """The direction distribution (per sr) after ``N >= 1`` Henyey-Greenstein events, ``N`` Poisson with
    mean ``ell``, at angles ``theta`` (rad); ``corner``: one more event (moments times ``g^l``)."""
    degree = N_LEGENDRE - 1
    order = np.arange(N_LEGENDRE, dtype=np.float64)
    gl = np.power(g, order)
    ell = np.asarray(ell, dtype=np.float64)[:, None]
    x = ell * gl[None, :]
    with np.errstate(divide="ignore"):  # g^l underflows to 0: the moment is 0
        log_moment = -ell + x + np.log(-np.expm1(-x)) - np.log(-np.expm1(-ell))
    moments = np.exp(log_moment) * (gl[None, :] if corner else 1.0)
    moments[:, 0] = 1.0
    vander = np.polynomial.legendre.legvander(np.cos(np.asarray(theta, dtype=np.float64)), degree)
    return np.maximum((moments * (2 * order + 1) / (4 * np.pi)) @ vander.T, 0.0)


def model_tables(medium: Medium, corner: bool = False, angular: str = "tw") -> ModelTables:
    """Fill the tables for ``medium`` by calling the model package (eq. 18, P_MS, eq. 2).

    ``corner``: the angular table counts the event at the sample besides at least one more (``"tw"``:
    ``P_MS`` at :func:`mspsf.render.weights.corner_ell`; ``"poisson"``: one more HG event).
    ``angular``: ``"tw"`` (Tessendorf-Wasson ``P_MS``, the paper's), ``"poisson"``
    (:func:`poisson_phase`, Henyey-Greenstein or isotropic phase only) or ``"collimated"``
    (the medium's phase function in every row: the light keeps its direction up to the event at the
    sample; ``corner`` must be True)."""
    if angular == "collimated" and not corner:
        raise ValueError("angular = 'collimated' with corner = False; valid: corner True (the only turn)")
    from mspsf.render.weights import corner_ell

    ell = np.geomspace(ELL_MIN, ELL_MAX, N_ELL)
    theta2 = float(model.mean_square_angle(medium.phase))
    w2 = model.spread_variance_optical_coefficients(ell, medium.absorption, medium.scattering, theta2)
    factor = np.sqrt(np.asarray(w2, dtype=np.float64)) / ell
    u = np.linspace(0.0, 1.0, N_THETA)
    theta = np.pi * u * u
    if angular == "poisson":
        pms = poisson_phase(ell, theta, medium.phase.mean_cosine, corner)
    elif angular == "collimated":
        pms = np.tile(medium.phase.pdf(np.cos(theta)), (ell.size, 1))
    else:
        ell_phase = corner_ell(ell) if corner else ell
        pms = np.asarray(model.ms_phase(ell_phase[:, None], theta[None, :], medium.phase), dtype=np.float64)
    return ModelTables(
        log_ell=np.log(ell),
        width_factor=factor,
        u_theta=u,
        ms_phase=pms,
        alpha=1.0 / (2.0 * theta2),
        theta2=theta2,
    )
