"""What the photon walk records: tally names, the faces of the tank, and the tally grids.

Pure Python/numpy (no Dr.Jit). Lengths in mm. The laser-plane grid has bins of ``dx`` along the
beam over the whole tank length and an odd number of bins of ``dz`` across it, the centre bin
centred on the beam axis, restricted to the laser plane ``|y| < dy / 2``. The radial grid has the
same x bins and annuli ``i dr <= r < (i + 1) dr`` around the beam axis, ``r = sqrt(y^2 + z^2)``, out to
``r_max``. The side view has its own pixel grid over the (x, z) face of the tank seen from +y.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from mspsf.scene import Tank, check_positive

__all__ = [
    "DEFAULT_TALLIES",
    "FACES",
    "NO_FILTER",
    "RADIAL_TALLIES",
    "TALLY_NAMES",
    "ResolvedGrid",
    "TallyGrid",
    "parse_tallies",
]

# Slots of the per-batch accumulator (UInt64): written by the engines, read by mspsf.mc.result.
ACC_EVENTS = 0
ACC_FACE = 1  # 1..6: weight escaped through FACES[i - 1]
ACC_KILLED = 7  # weight removed by roulette
ACC_GAINED = 8  # weight added to roulette survivors
ACC_ABSORBED = 9
ACC_TRUNC_N = 10
ACC_TRUNC_W = 11
ACC_DONE = 12  # photons finished (sanity check)
ACC_SIZE = 16


TALLY_NAMES = (
    "slice",
    "fluence",
    "axis",
    "escape",
    "side_view",
    "radial",
    "radial_track_length",
    "slice_filters",
)
"""Every tally :func:`mspsf.mc.simulate` can compute; each is computed only when requested.
``slice_filters`` is the ``slice`` tally repeated for each of the run's ``filter_angles``, from the
same photons."""

DEFAULT_TALLIES = ("slice", "fluence", "axis", "escape")
"""What :func:`mspsf.mc.simulate` records when ``tallies`` is not given: slab, axis and escape tallies."""

RADIAL_TALLIES = ("radial", "radial_track_length")
"""The (order, r, x) tallies around the beam axis: ``radial`` (filtered event density and fluence,
collision score) and ``radial_track_length`` (the event density with a track-length score). They need
a homogeneous tank (the beam is always on the tank's axis)."""

NO_FILTER = 180.0
"""The ``filter`` coordinate's label for no direction filter (degrees: a half-angle of 180 keeps every
direction)."""

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")
"""The faces of the tank, in the order of the ``face`` coordinate: x- is the entry face x = 0."""


def parse_tallies(tallies: Iterable[str] | str | None) -> frozenset[str]:
    """The set of requested tally names; raises ValueError for an unknown name.

    >>> sorted(parse_tallies(["slice", "escape"]))
    ['escape', 'slice']
    """
    if tallies is None:
        return frozenset(DEFAULT_TALLIES)
    if isinstance(tallies, str):
        tallies = [tallies]
    try:
        names = [str(name) for name in tallies]
    except TypeError:
        raise ValueError(
            f"tallies = {tallies!r} is not a collection of names; valid names: {', '.join(TALLY_NAMES)}"
        ) from None
    unknown = [name for name in names if name not in TALLY_NAMES]
    if unknown:
        raise ValueError(
            f"tallies = {unknown!r} {'is' if len(unknown) == 1 else 'are'} unknown; "
            f"valid names: {', '.join(TALLY_NAMES)}"
        )
    return frozenset(names)


def _odd_count(half: float, step: float) -> int:
    """The largest odd number of bins of width ``step`` centred on 0 that fits in [-half, half]."""
    return 2 * max(0, math.floor(half / step - 0.5 + 1e-9)) + 1


MAX_BINS = 2**26
"""The most bins of one 2-D tally (0.5 GiB of 64-bit sums; Dr.Jit's arrays stop at 2**32 entries)."""


@dataclass(frozen=True)
class TallyGrid:
    """Bin sizes and extents of the tallies, in mm; None means "from the tank".

    Parameters
    ----------
    dx : float
        Bin length along the beam (default 1 mm). The tank length is split into
        ``round(length / dx)`` equal bins, so the bin used may differ slightly from ``dx``.
    dz : float
        Lateral bin width in the laser plane (default 1 mm). An odd number of bins, centred on the
        beam axis, covers ``|z| <= z_half``.
    dy : float
        Thickness of the laser plane ``|y| < dy / 2`` (default 2 mm).
    z_half : float or None
        Half the lateral range of the laser-plane grid; None (default) is half the tank height, so
        the grid covers the widest profile the tank can hold.
    axis_radius : float
        Radius of the cylinder around the beam axis for the ``axis`` tally (default 1 mm).
    view_dx, view_dz : float
        Pixel size of the side view (default 1 mm); it covers the whole x extent and ``|z| <=
        height / 2`` (odd count, centred on the axis).
    dr : float
        Width of the annuli of the radial tallies (default 1 mm).
    r_max : float or None
        Outer radius of the radial tallies; None (default) is half the smaller of the tank's width
        and height, the largest circle inside the cross-section (so every annulus is whole).
    """

    dx: float = 1.0
    dz: float = 1.0
    dy: float = 2.0
    z_half: float | None = None
    axis_radius: float = 1.0
    view_dx: float = 1.0
    view_dz: float = 1.0
    dr: float = 1.0
    r_max: float | None = None

    def __post_init__(self) -> None:
        for name in ("dx", "dz", "dy", "axis_radius", "view_dx", "view_dz", "dr"):
            object.__setattr__(self, name, check_positive(f"tally grid {name}", getattr(self, name), "mm"))
        for name in ("z_half", "r_max"):
            if getattr(self, name) is not None:
                object.__setattr__(
                    self, name, check_positive(f"tally grid {name}", getattr(self, name), "mm")
                )

    def resolve(self, tank: Tank) -> ResolvedGrid:
        """The concrete bins for ``tank``; raises ValueError where a bin does not fit the tank."""
        if self.dy > tank.width:
            raise ValueError(
                f"tally grid dy = {self.dy!r} mm is wider than the tank; "
                f"valid range: 0 < dy <= {tank.width} mm"
            )
        half = tank.height / 2 if self.z_half is None else min(self.z_half, tank.height / 2)
        if self.dz > 2 * half or self.view_dz > tank.height:
            raise ValueError(
                f"tally grid dz = {self.dz!r} mm / view_dz = {self.view_dz!r} mm exceeds the lateral range; "
                f"valid range: 0 < dz <= {2 * half} mm"
            )
        if self.axis_radius > min(tank.width, tank.height) / 2:
            raise ValueError(
                f"tally grid axis_radius = {self.axis_radius!r} mm does not fit the tank; "
                f"valid range: 0 < axis_radius <= {min(tank.width, tank.height) / 2} mm"
            )
        r_limit = min(tank.width, tank.height) / 2
        r_max = r_limit if self.r_max is None else min(self.r_max, r_limit)
        if self.dr > r_max:
            raise ValueError(
                f"tally grid dr = {self.dr!r} mm exceeds the radial range; valid range: 0 < dr <= {r_max} mm"
            )
        nx = max(1, round(tank.length / self.dx))
        nz = _odd_count(half, self.dz)
        nvx = max(1, round(tank.length / self.view_dx))
        nvz = _odd_count(tank.height / 2, self.view_dz)
        for what, size, extent in (
            ("laser-plane", nx * nz, "dx, dz"),
            ("side-view", nvx * nvz, "view_dx, view_dz"),
        ):
            if size > MAX_BINS:
                raise ValueError(
                    f"tank length = {tank.length!r} mm, height = {tank.height!r} mm give {size:.3g} {what} "
                    f"bins; valid: at most {MAX_BINS:.3g} (a shorter tank or larger {extent})"
                )
        return ResolvedGrid(
            nx=nx,
            dx=tank.length / nx,
            nz=nz,
            dz=self.dz,
            dy=self.dy,
            axis_radius=self.axis_radius,
            nvx=nvx,
            view_dx=tank.length / nvx,
            nvz=nvz,
            view_dz=self.view_dz,
            nr=max(1, math.floor(r_max / self.dr + 1e-9)),
            dr=self.dr,
        )


@dataclass(frozen=True)
class ResolvedGrid:
    """The bins actually used (mm): see :class:`TallyGrid`. x bins start at 0, z bins are centred on 0."""

    nx: int
    dx: float
    nz: int
    dz: float
    dy: float
    axis_radius: float
    nvx: int
    view_dx: float
    nvz: int
    view_dz: float
    nr: int = 1
    dr: float = 1.0

    @property
    def z0(self) -> float:
        """Lower edge of the first z bin (mm)."""
        return -self.nz * self.dz / 2

    @property
    def view_z0(self) -> float:
        """Lower edge of the first side-view row (mm)."""
        return -self.nvz * self.view_dz / 2

    @property
    def x(self) -> np.ndarray:
        """Centres of the x bins (mm)."""
        return (np.arange(self.nx) + 0.5) * self.dx

    @property
    def z(self) -> np.ndarray:
        """Centres of the z bins (mm)."""
        return self.z0 + (np.arange(self.nz) + 0.5) * self.dz

    @property
    def view_x(self) -> np.ndarray:
        """Centres of the side-view pixel columns (mm)."""
        return (np.arange(self.nvx) + 0.5) * self.view_dx

    @property
    def view_z(self) -> np.ndarray:
        """Centres of the side-view pixel rows (mm)."""
        return self.view_z0 + (np.arange(self.nvz) + 0.5) * self.view_dz

    @property
    def r_edges(self) -> np.ndarray:
        """Edges of the annuli of the radial tallies (mm), from 0 to ``nr * dr``."""
        return np.arange(self.nr + 1) * self.dr

    @property
    def r(self) -> np.ndarray:
        """Centres of the annuli, midway between their edges (mm)."""
        return (np.arange(self.nr) + 0.5) * self.dr

    @property
    def annulus_volumes(self) -> np.ndarray:
        """Volume of each radial bin, pi (r_hi^2 - r_lo^2) dx (mm^3), shape (nr,)."""
        edges = self.r_edges
        return math.pi * (edges[1:] ** 2 - edges[:-1] ** 2) * self.dx

    @property
    def voxel_volume(self) -> float:
        """Volume of one laser-plane bin, dx * dy * dz (mm^3)."""
        return self.dx * self.dy * self.dz

    @property
    def axis_volume(self) -> float:
        """Volume of one axis bin, pi r^2 dx (mm^3)."""
        return math.pi * self.axis_radius**2 * self.dx
