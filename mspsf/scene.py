"""What is simulated: phase functions, media, density grids, the beam and the tank.

All objects are frozen and validated when built: a bad value raises :class:`ValueError` naming the
parameter, its value and the valid range, before any simulation starts. Lengths are in mm,
coefficients in 1/mm. Coordinates: the beam travels along +x and enters the tank at x = 0; y and z
are lateral, the laser plane is y = 0, and the tank spans y in [-width/2, width/2] and
z in [-height/2, height/2].
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "Beam",
    "DensityGrid",
    "HenyeyGreenstein",
    "Isotropic",
    "Medium",
    "PhaseFunction",
    "Tank",
    "check_finite_nonnegative",
    "check_positive",
]


def _check_finite(name: str, value: Any, valid: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number; valid range: {valid}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} = {value!r} is not finite; valid range: {valid}")
    return number


def check_finite_nonnegative(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise ValueError unless it is finite and >= 0."""
    valid = f"finite and >= 0{(' ' + unit) if unit else ''}"
    number = _check_finite(name, value, valid)
    if number < 0:
        raise ValueError(f"{name} = {value!r} is negative; valid range: {valid}")
    return number


def check_positive(name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise ValueError unless it is finite and > 0."""
    valid = f"finite and > 0{(' ' + unit) if unit else ''}"
    number = _check_finite(name, value, valid)
    if number <= 0:
        raise ValueError(f"{name} = {value!r} is not positive; valid range: {valid}")
    return number


@dataclass(frozen=True)
class HenyeyGreenstein:
    """Henyey-Greenstein phase function with mean cosine ``g`` (-1 < g < 1).

    >>> HenyeyGreenstein(0.9).pdf(np.array([1.0])).round(2)  # per steradian, forward peak
    array([15.12])
    """

    g: float

    def __post_init__(self) -> None:
        g = _check_finite("g", self.g, "-1 < g < 1")
        if not -1.0 < g < 1.0:
            raise ValueError(f"g = {self.g!r} is outside the valid range -1 < g < 1")
        object.__setattr__(self, "g", g)

    @property
    def mean_cosine(self) -> float:
        """The mean cosine of the scattering angle (= g)."""
        return self.g

    def pdf(self, cos_theta: np.ndarray) -> np.ndarray:
        """Probability density per steradian of scattering by the angle with this cosine."""
        cos_theta = np.asarray(cos_theta, dtype=np.float64)
        g = self.g
        denominator = 1.0 + g * g - 2.0 * g * cos_theta
        return (1.0 - g * g) / (4.0 * np.pi * denominator * np.sqrt(denominator))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "henyey_greenstein", "g": self.g}


@dataclass(frozen=True)
class Isotropic:
    """Isotropic phase function, 1 / (4 pi) per steradian.

    >>> Isotropic().mean_cosine
    0.0
    """

    @property
    def mean_cosine(self) -> float:
        """The mean cosine of the scattering angle (= 0)."""
        return 0.0

    def pdf(self, cos_theta: np.ndarray) -> np.ndarray:
        """Probability density per steradian (constant 1 / (4 pi))."""
        return np.full_like(np.asarray(cos_theta, dtype=np.float64), 1.0 / (4.0 * np.pi))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "isotropic"}


PhaseFunction = HenyeyGreenstein | Isotropic


def phase_from_dict(data: dict[str, Any]) -> PhaseFunction:
    """Rebuild a phase function from :meth:`to_dict` output."""
    if data["type"] == "henyey_greenstein":
        return HenyeyGreenstein(data["g"])
    if data["type"] == "isotropic":
        return Isotropic()
    raise ValueError(f"phase type = {data['type']!r} is unknown; valid: 'henyey_greenstein', 'isotropic'")


@dataclass(frozen=True)
class Medium:
    """A participating medium: absorption and scattering coefficients in 1/mm and a phase function.

    In a heterogeneous tank the coefficients are cross-sections: the local coefficients are
    ``absorption * rho(x)`` and ``scattering * rho(x)`` for the tank's density grid ``rho``.

    >>> m = Medium(absorption=0.0003, scattering=0.4611, phase=HenyeyGreenstein(0.9))
    >>> round(m.extinction, 4)
    0.4614
    """

    absorption: float
    scattering: float
    phase: PhaseFunction = field(default_factory=lambda: HenyeyGreenstein(0.9))

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "absorption", check_finite_nonnegative("absorption", self.absorption, "1/mm")
        )
        object.__setattr__(
            self, "scattering", check_finite_nonnegative("scattering", self.scattering, "1/mm")
        )
        if not isinstance(self.phase, (HenyeyGreenstein, Isotropic)):
            raise ValueError(
                f"phase = {self.phase!r} is not a phase function; valid: HenyeyGreenstein(g) or Isotropic()"
            )

    @property
    def extinction(self) -> float:
        """c = a + b in 1/mm."""
        return self.absorption + self.scattering

    @property
    def albedo(self) -> float:
        """b / c (0 for an empty medium)."""
        c = self.extinction
        return self.scattering / c if c > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"absorption": self.absorption, "scattering": self.scattering, "phase": self.phase.to_dict()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Medium:
        return cls(data["absorption"], data["scattering"], phase_from_dict(data["phase"]))


@dataclass(frozen=True, eq=False)
class DensityGrid:
    """A density field rho >= 0 on a regular grid of cell-centred voxels spanning a box.

    ``values`` has shape (nx, ny, nz): axis 0 runs along x, axis 1 along y, axis 2 along z. Inside a
    voxel the density is constant (nearest-voxel lookup). The array is copied and made read-only.

    >>> DensityGrid(np.ones((4, 3, 2))).shape
    (4, 3, 2)
    """

    values: np.ndarray

    def __post_init__(self) -> None:
        values = np.array(self.values, dtype=np.float64, copy=True)
        if values.ndim != 3 or min(values.shape) < 1:
            raise ValueError(
                f"density grid shape = {values.shape} is not valid; expected 3 axes (nx, ny, nz), each >= 1"
            )
        if not np.all(np.isfinite(values)):
            raise ValueError("density grid holds non-finite values; valid range: finite and >= 0")
        if values.min() < 0:
            raise ValueError(f"density grid minimum = {float(values.min()):g} is negative; valid range: >= 0")
        values.setflags(write=False)
        object.__setattr__(self, "values", values)

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.values.shape  # type: ignore[return-value]

    @property
    def maximum(self) -> float:
        return float(self.values.max())

    def digest(self) -> str:
        """SHA-256 of the shape and the float64 values, for content addressing."""
        h = hashlib.sha256(repr(self.values.shape).encode())
        h.update(np.ascontiguousarray(self.values).tobytes())
        return h.hexdigest()

    def __eq__(self, other: object) -> bool:
        return isinstance(other, DensityGrid) and self.digest() == other.digest()

    def __hash__(self) -> int:
        return hash(self.digest())


@dataclass(frozen=True)
class Beam:
    """The laser: a collimated beam along +x entering at the centre of the x = 0 face.

    ``radius`` (mm) is the radius of a uniform disk of entry points; 0 is a pencil beam.
    """

    radius: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check_finite_nonnegative("beam radius", self.radius, "mm"))

    def to_dict(self) -> dict[str, Any]:
        return {"radius": self.radius}


DEFAULT_TANK_WIDTH = 1000.0  # mm; measured: doubling it changes no reported FWHM by > 0.02 % (see Tank)
DEFAULT_TANK_HEIGHT = 1000.0  # mm; chosen together with the width (see Tank)


@dataclass(frozen=True, eq=False)
class Tank:
    """The laser-in-tank experiment: a box x in [0, length], |y| <= width/2, |z| <= height/2 (mm).

    The walls are index-matched: a photon that leaves the box is gone. With ``density`` given, the
    medium is heterogeneous with local coefficients ``medium.absorption * rho`` and
    ``medium.scattering * rho`` (1/mm), the grid spanning the whole box (the Monte Carlo engine
    simulates it exactly, by delta tracking).

    The default cross-section, 1000 x 1000 mm, was chosen by measurement
    (``benchmarks/tank_size.py``, engine of :mod:`mspsf.mc`): for a = 0.0003 /mm, HG g = 0.9,
    b in {0.05, 0.1, 0.2, 0.4611} /mm and length 184 mm, the FWHM of the z profiles of the
    ``slice`` tally (max_angle 5 deg, |y| < 1 mm, 5 mm z bins, x averaged over +-5 mm) and of the
    scattered fluence at x = 60, 120, 180 mm, 2e7 photons per tank (4 seeds), were compared with a
    2000 x 2000 mm tank. With the same seeds (common random numbers, which resolve the wall's
    effect far below the statistical error) doubling changed no FWHM by more than 0.011 % (the
    largest: scattered fluence, b = 0.05, x = 180 mm, -0.011 +- 0.011 %; all others <= 0.001 %).
    With independent seeds the scattered-fluence FWHM differences are all within 1.7 standard
    errors: at x = 60 / 120 / 180 mm, b = 0.4611: 82.1 / 163.4 / 194.2 mm in the default tank vs
    83.0 / 161.0 / 191.3 mm doubled (+1.0 +- 0.6 %, -1.5 +- 0.9 %, -1.5 +- 2.2 %); b = 0.2:
    39.5 / 142.9 / 188.5 vs 39.0 / 144.4 / 193.3 mm; b = 0.1: 9.85 / 75.8 / 150.5 vs
    9.81 / 75.4 / 150.4 mm; b = 0.05: 6.59 / 11.7 / 50.1 vs 6.59 / 11.8 / 52.7 mm (+5 +- 3 %).
    The slice FWHM is 5.13 / 5.73 / 7.03 mm at b = 0.05 (doubled, other seeds: 5.13 / 5.74 /
    6.98 mm); for the denser media the slice (a sparse tally: few photons within 5 deg of +x far
    from the entry, plus a sharp core) gives an FWHM whose statistical scatter at 2e7 photons is
    10-30 %, too large for an independent-seed comparison, while the same-seed one shows 0.000 %.
    The weight leaving
    through the side walls of the default tank is 2.4e-2 (b = 0.05), 1.2e-2 (0.1), 3.7e-3 (0.2)
    and 6.7e-4 (0.4611) of the launched power. For comparison, doubling a 500 mm tank changes the
    scattered-fluence FWHM by up to 0.8 % and doubling a 250 mm tank by up to 22 % (b = 0.4611,
    x = 180 mm), so 1000 mm leaves a wide margin.
    """

    medium: Medium
    length: float = 184.0
    width: float = DEFAULT_TANK_WIDTH
    height: float = DEFAULT_TANK_HEIGHT
    beam: Beam = field(default_factory=Beam)
    density: DensityGrid | None = None

    def __post_init__(self) -> None:
        for name in ("length", "width", "height"):
            object.__setattr__(self, name, check_positive(f"tank {name}", getattr(self, name), "mm"))
        if not isinstance(self.medium, Medium):
            raise ValueError(f"medium = {self.medium!r} is not a Medium")
        if not isinstance(self.beam, Beam):
            raise ValueError(f"beam = {self.beam!r} is not a Beam")
        if self.density is not None and not isinstance(self.density, DensityGrid):
            object.__setattr__(self, "density", DensityGrid(self.density))
        limit = min(self.width, self.height) / 2
        if self.beam.radius > limit:
            raise ValueError(
                f"beam radius = {self.beam.radius!r} mm does not fit the entry face; "
                f"valid range: 0 to {limit} mm"
            )

    @property
    def bounds(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """(min corner, max corner) of the box in mm."""
        return (0.0, -self.width / 2, -self.height / 2), (self.length, self.width / 2, self.height / 2)

    @property
    def homogeneous(self) -> bool:
        return self.density is None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable description; the density grid appears as its digest and shape."""
        data: dict[str, Any] = {
            "medium": self.medium.to_dict(),
            "length": self.length,
            "width": self.width,
            "height": self.height,
            "beam": self.beam.to_dict(),
            "density": None,
        }
        if self.density is not None:
            data["density"] = {"shape": list(self.density.shape), "sha256": self.density.digest()}
        return data

    def digest(self) -> str:
        """SHA-256 of :meth:`to_dict`, for content addressing."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Tank) and self.digest() == other.digest()

    def __hash__(self) -> int:
        return hash(self.digest())
