"""How Algorithm 2's multiple-scattering contribution is read (:class:`MSWeight`) and its host-side factors.

Notation: ``b = C_sca rho``, ``c = (C_abs + C_sca) rho``, the transport extinction
``kappa = (C_abs + C_sca (1 - g)) rho`` (1/mm); ``col1``, ``col2`` the column densities (mm) of the camera
leg (box entry to the sample ``x_i``) and of the light leg (``x_i`` to the light, inside the box);
``ell_1 = C_sca col1``, ``ell_2 = C_sca col2``, ``ell = ell_1 + ell_2``. ``U = E exp(-c col2) V`` is the
unscattered light (the attenuated light volume of Algorithm 1), ``gauss_w`` the pyramid's blur of
width ``w`` at ``x_i``.

**The source** (``source``). Eq. 16 blurs the scattering source ``b(x') L0(x')`` under the Gaussian
and integrates along the path in ``ds``; eq. 17 rewrites the integral in ``d ell = b ds`` and blurs
``L0`` alone, which moves ``b`` from the source point ``x'`` to the point ``x_i`` on the camera ray.
The two agree only in homogeneous media. ``"eq16"`` scores ``step * weight * gauss_w[b X](x_i)``
(the pyramid is built from ``b X`` per voxel, ``X`` the light quantity of the reading); ``"eq17"``
scores ``b(x_i) step * weight * gauss_w[X](x_i)``, the discretisation of eq. 17's ``d ell`` with the
``d ell = b(x_i) step`` of Algorithm 2's line 4 (line 15 prints ``Ltotal += L * weight`` without
the measure, which would make the sum depend on the number of steps).

**The transport** (``transport``):

- ``"extinction"``: line 13 as printed, ``weight = exp(-(c/b) ell) exp(-C) P_MS(ell, theta)`` on
  ``X = U``: the light leg attenuated a second time (``U`` already is) and single scattering kept.
  Every later event is a loss here, although ``P_MS`` and the blur redistribute that light.
- ``"similarity"``: eq. 15's source, the first scattering ``b U``, after which the scattered light
  travels with ``kappa`` (HG moments multiply: after a path ``s`` with Poisson events the energy is
  down by ``e^{-a s}`` and the mean cosine by ``e^{-b (1 - g) s}``, so the forward flux decays as
  ``e^{-kappa s}``). With the first event anywhere on a path of length ``s``:
  ``int_0^s b e^{-c u} e^{-kappa (s - u)} du = (b / (c - kappa)) (e^{-kappa s} - e^{-c s})``, whose
  ``kappa -> c`` limit is ``ell exp(-(c/b) ell)``: the paper's attenuation (times the ``ell`` of the first
  event). Split at ``x_i`` it needs two light volumes: ``D = E V b T(col2)`` (first event on the light
  leg; :func:`scattered_share`) and ``U`` (first event on the camera leg), and the sample scores
  ``X = D e^{-kappa col1} + U b T(col1)`` (``camera_leg = "transport"``). ``camera_leg = "extinction"``
  scores ``X = D e^{-c col1}``: the camera ray's radiance is exact with the full extinction and the
  last event at ``x_i`` (an event on the camera leg sends the light off the ray; the camera sees it
  where that event is, as another sample's corner).

``curvature``: line 12's ``exp(-alpha theta^2 / ell)``, ``alpha = 1 / (2 <theta^2>)`` (the paper's other
value ``1 / (4 (1 - g))`` equals it only at small angles); ``P_MS`` already is the distribution of
the total turn after ``ell`` events, so the term counts the angular penalty twice.

``corner``: the turn after the event at ``x_i`` and at least one more (for ``P_MS`` the mean number of
events ``1 + ell / (1 - e^-ell)`` instead of ``ell / (1 - e^-ell)``: :func:`corner_ell`).

``angular``: the direction distribution of the light arriving at ``x_i`` (before the event there):
``"tw"`` Tessendorf-Wasson's ``P_MS`` (the paper's), ``"poisson"`` the direction after a Poisson number
of HG events (:func:`mspsf.render.tables.poisson_phase`), ``"collimated"`` the light's own direction,
turned only by the event at ``x_i`` (``HG(theta)``): the forward part of the split keeps the light's
direction. Only with ``diffuse`` and ``corner``.

``diffuse``: the split of the phase function, ``f = g^m`` of every event (the first included) stays in
the forward part, which then decays with ``a + b (1 - f)`` (:meth:`MSWeight.forward_fraction`; ``m = 2``
is delta-Eddington, the renderer's order comes from the medium), and the rest, which leaves the beam
along ``HG_{(g - f) / (1 - f)}``, solved by discrete ordinates
(:mod:`mspsf.render.ordinates`) and added at the camera. Only with the similarity transport, the exact
camera leg and ``angular "collimated"``.

``blur_path``: ``"whole"`` takes the width ``(s1 + s2) F(ell)`` and the turn's ``ell = ell_1 + ell_2``
over the whole path (lines 1-8); ``"light_leg"`` over the light leg alone, ``s2 F(ell_2)`` and
``ell_2``: with the camera leg exact (``e^{-c col1}``, the last event at ``x_i``) the path from ``x_i``
to the camera is the ray itself, which neither blurs nor turns. Only with the similarity transport and
the exact camera leg.

Named readings (:attr:`MSWeight.READINGS`): :meth:`MSWeight.paper` (Algorithm 2 as printed),
:meth:`MSWeight.both_legs` (the similarity transport on both legs: counts the camera leg's events twice
near a small light), :meth:`MSWeight.corrected` (the camera leg exact, no diffuse light: too dark in
dense media) and :meth:`MSWeight.ordinates` (the default). The readings retired in issue 24 (previous,
diffusive, split, collimated and their variants) and their measured numbers are in docs/renderer.md.
Nothing is fitted to the references.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

__all__ = [
    "ANGULARS", "BLUR_PATHS", "CAMERA_LEGS", "SOURCES", "TRANSPORTS", "MSWeight", "corner_ell",
    "scattered_share", "transport_coefficient",
]  # fmt: skip

SOURCES = ("eq16", "eq17")
TRANSPORTS = ("extinction", "similarity")
BLUR_PATHS = ("whole", "light_leg")
ANGULARS = ("tw", "poisson", "collimated")
CAMERA_LEGS = {"extinction": ("extinction",), "similarity": ("transport", "extinction")}


@dataclass(frozen=True)
class MSWeight:
    """How Algorithm 2's contribution (lines 9-15) is read; see the module docstring."""

    transport: str = "similarity"
    source: str = "eq17"
    camera_leg: str = "extinction"
    curvature: bool = False
    corner: bool = True
    angular: str = "collimated"
    diffuse: bool = True
    blur_path: str = "light_leg"

    def __post_init__(self) -> None:
        for name, valid in (("transport", TRANSPORTS), ("source", SOURCES), ("angular", ANGULARS),
                            ("blur_path", BLUR_PATHS)):  # fmt: skip
            if getattr(self, name) not in valid:
                raise ValueError(f"{name} = {getattr(self, name)!r}; valid: {', '.join(valid)}")
        legs = CAMERA_LEGS[self.transport]
        if self.camera_leg not in legs:
            raise ValueError(
                f"camera_leg = {self.camera_leg!r}; valid with transport {self.transport!r}: "
                f"{', '.join(legs)}"
            )
        exact_camera_leg = (self.transport, self.camera_leg) == ("similarity", "extinction")
        if self.diffuse and not (exact_camera_leg and self.angular == "collimated"):
            raise ValueError(
                f"diffuse = True with transport {self.transport!r}, camera_leg {self.camera_leg!r}, angular "
                f"{self.angular!r}; valid: transport 'similarity', camera_leg 'extinction', angular "
                "'collimated' (its forward part is the delta of the split, which keeps the light's direction)"
            )
        if self.blur_path == "light_leg" and not exact_camera_leg:
            raise ValueError(
                f"blur_path = 'light_leg' with transport {self.transport!r}, camera_leg {self.camera_leg!r}; "
                "valid: transport 'similarity' with camera_leg 'extinction' (its camera leg is exact and "
                "its source the first event on the light leg; the extinction transport's ell is the whole "
                "path's)"
            )
        if self.angular == "collimated" and not (self.diffuse and self.corner):
            raise ValueError(
                f"angular 'collimated' with diffuse {self.diffuse!r}, corner {self.corner!r}; valid: both "
                "True (the forward part keeps the light's direction only as the delta of the split, and the "
                "event at x_i is then its only turn)"
            )

    @classmethod
    def paper(cls, source: str = "eq17") -> MSWeight:
        """Algorithm 2 as printed: line 13 with the light leg attenuated twice, single scattering not
        excluded, the curvature term, ``P_MS``; eq. 17's source (``b`` at ``x_i``, line 4's ``d ell`` as
        the measure)."""
        return cls("extinction", source, "extinction", True, False, "tw", diffuse=False, blur_path="whole")

    @classmethod
    def both_legs(cls, source: str = "eq16") -> MSWeight:
        """The similarity transport on both legs (two pyramids), ``P_MS``, no curvature: it counts
        the camera leg's events twice near a small light (see the module docstring)."""
        return cls("similarity", source, "transport", False, False, "tw", diffuse=False, blur_path="whole")

    @classmethod
    def corrected(cls, source: str = "eq16") -> MSWeight:
        """First scattering as the source, the transport extinction on the light leg, the camera leg
        exact, the turn after the event at ``x_i`` and at least one more (Poisson HG), no diffuse light."""
        return cls(source=source, angular="poisson", diffuse=False, blur_path="whole")

    @classmethod
    def ordinates(cls, source: str = "eq17") -> MSWeight:
        """The default: the corrected reading's camera leg, the split of every event (the forward part
        takes the share ``g^m``, collimated, blurred and turned over the light leg) and the
        rest of the scattered light solved by discrete ordinates (:mod:`mspsf.render.ordinates`)."""
        return cls(source=source)

    def forward_fraction(self, g: float, order: int = 2) -> float:
        """``f``, the share of every later scattering event that stays in the forward part (which then
        decays with ``a + b (1 - f)``): ``g^order`` for the split of the diffuse readings (order 2:
        delta-Eddington), else ``g`` (the transport approximation); with ``diffuse`` the first event is
        split so too."""
        return g**order if self.diffuse else g

    @property
    def light_volumes(self) -> tuple[str, ...]:
        """The light volumes whose pyramids this reading looks up: ``unscattered`` (``U``), ``scattered``
        (``D``)."""
        if self.transport == "extinction":
            return ("unscattered",)
        return ("scattered",) if self.camera_leg == "extinction" else ("scattered", "unscattered")

    READINGS: ClassVar[tuple[str, ...]] = ("paper", "both_legs", "corrected", "ordinates")

    @property
    def label(self) -> str:
        """A short name: the named reading and its source, or the nearest named one (the fewest fields
        differ; the earlier one on a tie) and what differs."""
        for name in self.READINGS:
            for source in SOURCES:
                if self == getattr(MSWeight, name)(source):
                    return f"{name}, {source}"

        changes = {
            name: [
                f"{f.name} {getattr(self, f.name)}"
                for f in fields(self)
                if getattr(self, f.name) != getattr(getattr(MSWeight, name)(self.source), f.name)
            ]
            for name in self.READINGS
        }
        nearest = min(self.READINGS, key=lambda name: len(changes[name]))  # the earlier one on a tie
        return ", ".join([f"{nearest}, {self.source}", *changes[nearest]])


def transport_coefficient(absorption: float, scattering: float, g: float) -> float:
    """``kappa = a + b (1 - g)`` per unit density (1/mm): the similarity (transport) extinction."""
    return absorption + scattering * (1.0 - g)


def scattered_share(column: np.ndarray, absorption: float, scattering: float, g: float) -> np.ndarray:
    """``b T(col) = (b / (c - kappa)) (e^{-kappa col} - e^{-c col})`` per unit light (dimensionless):
    the forward light after a first event on a leg of column density ``col`` (mm), with ``b``, ``c``,
    ``kappa`` per unit density. Evaluated as ``b col e^{-kappa col} (1 - e^{-y}) / y`` with
    ``y = (c - kappa) col``, so that ``g -> 0`` (``kappa -> c``) is its limit ``b col e^{-c col}``."""
    col = np.asarray(column, dtype=np.float64)
    c = absorption + scattering
    y = (c - transport_coefficient(absorption, scattering, g)) * col
    big = np.abs(y) > 1e-8
    ratio = np.where(big, -np.expm1(-y) / np.where(big, y, 1.0), 1.0 - 0.5 * y)
    return scattering * col * np.exp(-transport_coefficient(absorption, scattering, g) * col) * ratio


def corner_ell(ell: np.ndarray) -> np.ndarray:
    """The ``ell'`` whose Tessendorf-Wasson event count ``ell' / (1 - e^-ell')`` is
    ``1 + ell / (1 - e^-ell)``: the event at the sample plus the others (at least one). Newton's method,
    float64."""
    ell = np.asarray(ell, dtype=np.float64)
    n_target = 1.0 + ell / -np.expm1(-ell)
    x = n_target.copy()  # n(x) ~ x for large x, and n >= 1 everywhere
    for _ in range(60):
        e = np.exp(-x)
        one_minus = -np.expm1(-x)
        n = x / one_minus
        dn = (one_minus - x * e) / one_minus**2
        x = np.maximum(x - (n - n_target) / dn, 1e-9)
    return x
