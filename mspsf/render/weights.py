"""How Algorithm 2's multiple-scattering contribution is read (:class:`MSWeight`) and its host-side factors.

Notation: ``b = C_sca rho``, ``c = (C_abs + C_sca) rho``, the transport extinction
``kappa = (C_abs + C_sca (1 - g)) rho`` (1/mm); ``col1``, ``col2`` the column densities (mm) of the camera
leg (box entry to the sample ``x_i``) and of the light leg (``x_i`` to the light, inside the box);
``ell_1 = C_sca col1``, ``ell_2 = C_sca col2``, ``ell = ell_1 + ell_2``. ``U = E exp(-c col2) V`` is the
unscattered light (the attenuated light volume of Algorithm 1), ``gauss_w`` the pyramid's blur of
width ``w`` at ``x_i``.

Two choices are independent of each other:

**The source** (``source``). Eq. 16 blurs the scattering source ``b(x') L0(x')`` under the Gaussian
and integrates along the path in ``ds``; eq. 17 rewrites the integral in ``d ell = b ds`` and blurs
``L0`` alone, which moves ``b`` from the source point ``x'`` to the point ``x_i`` on the camera ray.
The two agree only in homogeneous media. ``"eq16"`` scores ``step * weight * gauss_w[b X](x_i)``
(the pyramid is built from ``b X`` per voxel, ``X`` the light quantity of the reading); ``"eq17"``
scores ``b(x_i) step * weight * gauss_w[X](x_i)``, the discretisation of eq. 17's ``d ell`` with the
``d ell = b(x_i) step`` of Algorithm 2's line 4 (line 15 prints ``Ltotal += L * weight`` without
the measure, which would make the sum depend on the number of steps).

**The transport** (``transport``):

- ``"extinction"``: line 13, ``weight = exp(-(c/b) ell) exp(-C) P_MS(ell, theta)`` on ``X = U``, with
  the switches ``light_leg`` (apply ``exp(-(c/b) ell_2)`` although ``U`` is already attenuated along
  the light leg: literal, counts the light leg twice), ``exclude_single`` (times ``1 - e^-ell``, the
  probability of an event besides the one at ``x_i``: the ray marcher already renders single
  scattering), ``camera_leg`` (``"extinction"`` ``c/b`` as printed, or ``"absorption"`` ``a/b``).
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
  where that event is, as another sample's corner). The width, ``theta`` and ``ell`` are line 3-11's.

``curvature``: line 12's ``exp(-alpha theta^2 / ell)``, ``alpha = 1 / (2 <theta^2>)`` (the paper's other
value ``1 / (4 (1 - g))`` equals it only at small angles); ``P_MS`` already is the distribution of
the total turn after ``ell`` events, so the term counts the angular penalty twice.

``corner``: ``P_MS`` of the turn after the event at ``x_i`` and at least one more, the mean number of
events ``1 + ell / (1 - e^-ell)`` instead of ``ell / (1 - e^-ell)`` (:func:`corner_ell`).

``diffuse``: add the diffuse field of the energy that the forward part ``D`` loses at ``b (1 - g)``
(:mod:`mspsf.render.diffuse`); only with the similarity transport and the exact camera leg.

``first_split``: split the first event as every later one: of the first scattering ``b U`` the share
``g`` (the first HG moment) goes into the forward part, ``g D``, and ``1 - g`` into the diffuse field,
whose source becomes ``Q = b (1 - g) (U + g D)``; without it the first event puts all of ``b U`` into
``D``, whose Poisson-HG turn spreads it in angle but whose blur keeps it near the line to the light.
Energy is kept either way; only with ``diffuse``.

``closure``: the radiance that the diffuse field's two moments ``phi``, ``F`` stand for when the camera
scores them (:func:`mspsf.render.marching.march_diffuse`): ``"p1"``, ``(phi + 3 F . w) / (4 pi)``, which
goes negative (clipped) and puts a free-streaming beam's light at every angle; ``"hg"``, an HG lobe about
``F`` with mean cosine ``|F| / phi`` (the same two moments, positive, the beam itself in the
free-streaming limit), whose in-scattering with the HG phase is exactly the HG lobe of mean cosine
``g |F| / phi``. Only with ``diffuse``.

``angular``: the direction distribution of the light arriving at ``x_i`` (before the event there):
``"tw"`` Tessendorf-Wasson's ``P_MS`` (the paper's), ``"poisson"`` the direction after a Poisson number
of HG events (:func:`mspsf.render.tables.poisson_phase`), ``"collimated"`` the light's own direction:
with ``first_split`` the forward part ``g D`` carries exactly the first moment of all the scattered
light (``e^{-b (1 - g) s} - e^{-b s}``, HG moments multiply) while the diffuse field's source is
isotropic, so in the transport approximation whose bookkeeping the split follows the forward part keeps
its direction, and the event at ``x_i`` (``corner``) is its only turn, ``HG(theta)``. The Poisson turn
also gives the forward part the wide angles that the diffuse field already carries (measured in
homogeneous cubes: docs/renderer.md). Only with ``first_split`` and ``corner``.

``first_flight``: the diffuse field's uncollided light computed exactly (a convolution with
``e^{-c r} / (4 pi r^2)``) and only what it scatters diffused
(:func:`mspsf.render.diffuse.first_collision_field`): flux-limited diffusion alone has the light
streaming down the gradient and is too dark where the medium is thin in transport terms. Only with
``diffuse``.

``solver``: how the diffuse light is solved (only with ``diffuse``). ``"diffusion"``: the split above
(``g`` of every event forward, ``1 - g`` into an isotropic source) and flux-limited diffusion
(:mod:`mspsf.render.diffuse`, with ``first_flight`` and ``closure``). ``"ordinates"`` (the default):
the delta-Eddington split, ``f = g^2`` of every event forward (the forward part decays with
``a + b (1 - f)``: :meth:`MSWeight.forward_fraction`) and the rest, which leaves the beam along
``HG_{g / (1 + g)}``, solved by discrete ordinates (:mod:`mspsf.render.ordinates`); with ``first_split``
and ``angular "collimated"`` only (the delta's light keeps the light's direction).

``blur_path``: ``"whole"`` takes the width ``(s1 + s2) F(ell)`` and the turn's ``ell = ell_1 + ell_2``
over the whole path (lines 1-8); ``"light_leg"`` over the light leg alone, ``s2 F(ell_2)`` and
``ell_2``: with the camera leg exact (``e^{-c col1}``, the last event at ``x_i``) the path from ``x_i``
to the camera is the ray itself, which neither blurs nor turns. Only with the similarity transport and
the exact camera leg.

Named readings: :meth:`MSWeight.paper` (Algorithm 2 as printed, eq. 17's source),
:meth:`MSWeight.previous` (the default before the similarity reading), :meth:`MSWeight.both_legs`,
:meth:`MSWeight.corrected` (the default before the diffuse field), :meth:`MSWeight.diffusive` (the
default before the split), :meth:`MSWeight.split` (eq. 17's source: the last event is at ``x_i``, so
``b(x_i)`` belongs there, and ``D`` already holds the first event's ``b`` along the light leg),
:meth:`MSWeight.collimated` (the split with the forward part collimated and the diffuse field's first
flight exact), :meth:`MSWeight.ordinates` (the default: the collimated reading with the delta-Eddington
split and the rest by discrete ordinates). Nothing is fitted to the references.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

__all__ = [
    "ANGULARS", "BLUR_PATHS", "CAMERA_LEGS", "CLOSURES", "SOLVERS", "SOURCES", "TRANSPORTS", "MSWeight",
    "corner_ell", "higher_order_share", "scattered_share", "transport_coefficient",
]  # fmt: skip

SOURCES = ("eq16", "eq17")
TRANSPORTS = ("extinction", "similarity")
BLUR_PATHS = ("whole", "light_leg")
CLOSURES = ("p1", "hg")
ANGULARS = ("tw", "poisson", "collimated")
SOLVERS = ("diffusion", "ordinates")
CAMERA_LEGS = {"extinction": ("extinction", "absorption"), "similarity": ("transport", "extinction")}


@dataclass(frozen=True)
class MSWeight:
    """How Algorithm 2's contribution (lines 9-15) is read; see the module docstring."""

    transport: str = "similarity"
    source: str = "eq17"
    camera_leg: str = "extinction"
    curvature: bool = False
    corner: bool = True
    angular: str = "collimated"
    light_leg: bool = False
    exclude_single: bool = True
    diffuse: bool = True
    blur_path: str = "light_leg"
    first_split: bool = True
    closure: str = "hg"
    first_flight: bool = False
    solver: str = "ordinates"

    def __post_init__(self) -> None:
        if self.transport not in TRANSPORTS:
            raise ValueError(f"transport = {self.transport!r}; valid: {', '.join(TRANSPORTS)}")
        if self.source not in SOURCES:
            raise ValueError(f"source = {self.source!r}; valid: {', '.join(SOURCES)}")
        if self.angular not in ANGULARS:
            raise ValueError(f"angular = {self.angular!r}; valid: {', '.join(ANGULARS)}")
        legs = CAMERA_LEGS[self.transport]
        if self.camera_leg not in legs:
            raise ValueError(
                f"camera_leg = {self.camera_leg!r}; valid with transport {self.transport!r}: "
                f"{', '.join(legs)}"
            )
        exact_camera_leg = (self.transport, self.camera_leg) == ("similarity", "extinction")
        if self.diffuse and not exact_camera_leg:
            raise ValueError(
                f"diffuse = True with transport {self.transport!r}, camera_leg {self.camera_leg!r}; valid: "
                "transport 'similarity' with camera_leg 'extinction' (its source is that reading's D)"
            )
        if self.closure not in CLOSURES:
            raise ValueError(f"closure = {self.closure!r}; valid: {', '.join(CLOSURES)}")
        if self.solver not in SOLVERS:
            raise ValueError(f"solver = {self.solver!r}; valid: {', '.join(SOLVERS)}")
        if self.diffuse and self.solver == "ordinates":
            if not (self.first_split and self.angular == "collimated"):
                raise ValueError(
                    f"solver 'ordinates' with first_split {self.first_split!r}, angular {self.angular!r}; "
                    "valid: first_split True, angular 'collimated' (its forward part is the delta of the "
                    "delta-Eddington split, which keeps the light's direction)"
                )
            if self.first_flight or self.closure != "hg":
                raise ValueError(
                    f"solver 'ordinates' with first_flight {self.first_flight!r}, closure {self.closure!r}; "
                    "valid: first_flight False, closure 'hg' (both belong to solver 'diffusion', whose field "
                    "has only two moments)"
                )
        if self.blur_path not in BLUR_PATHS:
            raise ValueError(f"blur_path = {self.blur_path!r}; valid: {', '.join(BLUR_PATHS)}")
        if self.blur_path == "light_leg" and not exact_camera_leg:
            raise ValueError(
                f"blur_path = 'light_leg' with transport {self.transport!r}, camera_leg {self.camera_leg!r}; "
                "valid: transport 'similarity' with camera_leg 'extinction' (its camera leg is exact and "
                "its source the first event on the light leg; the extinction transport's ell is the whole "
                "path's)"
            )
        if self.first_split and not self.diffuse:
            raise ValueError(
                "first_split = True with diffuse = False; valid: diffuse True (the first event's share 1 - g "
                "goes to the diffuse field)"
            )
        if self.first_flight and not self.diffuse:
            raise ValueError(
                "first_flight = True with diffuse = False; valid: diffuse True (it is the diffuse field's)"
            )
        if self.closure != "p1" and not self.diffuse:
            raise ValueError(
                f"closure = {self.closure!r} with diffuse = False; valid: 'p1' (no diffuse field)"
            )
        if self.angular == "collimated" and not (self.first_split and self.corner):
            raise ValueError(
                f"angular 'collimated' with first_split {self.first_split!r}, corner {self.corner!r}; valid: "
                "both True (the forward part keeps the light's direction only when it carries the first "
                "moment, and the event at x_i is then its only turn)"
            )
        if self.transport == "similarity" and (self.light_leg or not self.exclude_single):
            raise ValueError(
                f"light_leg = {self.light_leg!r}, exclude_single = {self.exclude_single!r}; valid with "
                "transport 'similarity': light_leg False, exclude_single True (its source is the first event)"
            )

    @classmethod
    def paper(cls, source: str = "eq17") -> MSWeight:
        """Algorithm 2 as printed: line 13 with the light leg attenuated twice, single scattering not
        excluded, the curvature term, ``P_MS``; eq. 17's source (``b`` at ``x_i``, line 4's ``d ell`` as
        the measure)."""
        return cls(
            "extinction", source, "extinction", True, False, "tw", light_leg=True, exclude_single=False,
            diffuse=False, blur_path="whole", first_split=False, closure="p1", first_flight=False,
        )  # fmt: skip

    @classmethod
    def previous(cls, source: str = "eq17") -> MSWeight:
        """The default before the similarity reading: light leg once, ``1 - e^-ell``, curvature on."""
        return cls(
            "extinction", source, "extinction", True, False, "tw", diffuse=False, blur_path="whole",
            first_split=False, closure="p1", first_flight=False,
        )  # fmt: skip

    @classmethod
    def both_legs(cls, source: str = "eq16") -> MSWeight:
        """The similarity transport on both legs (two pyramids), ``P_MS``, no curvature: it counts
        the camera leg's events twice near a small light (see the module docstring)."""
        return cls(
            "similarity", source, "transport", False, False, "tw", diffuse=False, blur_path="whole",
            first_split=False, closure="p1", first_flight=False,
        )  # fmt: skip

    @classmethod
    def corrected(cls, source: str = "eq16") -> MSWeight:
        """The default before the diffuse field: first scattering as the source, the transport
        extinction on the light leg, the camera leg exact, the turn after the event at ``x_i`` and at
        least one more (Poisson HG)."""
        return cls(
            source=source, angular="poisson", diffuse=False, blur_path="whole", first_split=False,
            closure="p1", first_flight=False,
        )  # fmt: skip

    @classmethod
    def diffusive(cls, source: str = "eq16") -> MSWeight:
        """The default before :meth:`split`: :meth:`corrected` plus the diffuse field of the energy its
        forward part loses at ``b (1 - g)`` (:mod:`mspsf.render.diffuse`)."""
        return cls(
            source=source, angular="poisson", blur_path="whole", first_split=False, closure="p1",
            first_flight=False, solver="diffusion",
        )  # fmt: skip

    @classmethod
    def split(cls, source: str = "eq17") -> MSWeight:
        """The default before :meth:`collimated`: :meth:`diffusive` with every event, the first included,
        split the same way (the share ``g`` stays in the forward part, ``1 - g`` feeds the diffuse field),
        the blur's width and the turn taken over the light leg (the camera leg is the ray itself), eq. 17's
        source (the last event, at the sample, needs ``b`` there), and the diffuse field's radiance an HG
        lobe (``closure "hg"``) instead of P1; the forward part turns as after the light leg's Poisson
        number of HG events."""
        return cls(source=source, angular="poisson", first_flight=False, solver="diffusion")

    @classmethod
    def collimated(cls, source: str = "eq17") -> MSWeight:
        """The default before :meth:`ordinates`: :meth:`split` with the forward part collimated
        (``angular "collimated"``: it carries the first moment of all the scattered light, the diffuse
        field the rest) and the diffuse field's first flight exact (``first_flight``;
        :func:`mspsf.render.diffuse.first_collision_field`)."""
        return cls(source=source, first_flight=True, solver="diffusion")

    @classmethod
    def ordinates(cls, source: str = "eq17") -> MSWeight:
        """The default: :meth:`collimated` with the delta-Eddington split (the forward part takes the
        share ``g^2`` of every event) and the rest of the scattered light solved by discrete ordinates
        (``solver "ordinates"``; :mod:`mspsf.render.ordinates`), which lets the once-scattered light
        leave the beam as an HG lobe instead of isotropically."""
        return cls(source=source)

    def forward_fraction(self, g: float) -> float:
        """``f``, the share of every later scattering event that stays in the forward part (which then
        decays with ``a + b (1 - f)``): ``g^2`` for the delta-Eddington split of the ordinates solver,
        else ``g`` (the transport approximation); with ``first_split`` the first event is split so too."""
        return g * g if self.diffuse and self.solver == "ordinates" else g

    @property
    def light_volumes(self) -> tuple[str, ...]:
        """The light volumes whose pyramids this reading looks up: ``unscattered`` (``U``), ``scattered``
        (``D``)."""
        if self.transport == "extinction":
            return ("unscattered",)
        return ("scattered",) if self.camera_leg == "extinction" else ("scattered", "unscattered")

    READINGS: ClassVar[tuple[str, ...]] = (
        "paper", "previous", "both_legs", "corrected", "diffusive", "split", "collimated", "ordinates",
    )  # fmt: skip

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


def higher_order_share(ell: float) -> float:
    """``1 - e^-ell``: the probability of at least one event besides the one at the sample, for
    ``ell`` (mean free paths) expected events on the path's two legs."""
    return float(-np.expm1(-ell)) if ell > 0 else 0.0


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
