"""The transport solution read like the Monte Carlo's laser-plane tallies, solved once per medium and cached.

:func:`mspsf.model.transport.transport_tallies` on a Monte Carlo dataset's laser-plane bins, read with its
FWHM estimator, stored (kind ``transport``). Lengths in mm, 1/mm. Method: docs/transport.md.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from mspsf.mc.result import tank_from_dict
from mspsf.model.transport import SOLVER_REVISION, TransportDiscretisation, transport_tallies
from mspsf.scene import Medium, Tank
from mspsf.store import Store, content_key
from mspsf.validate.dataset import profiles_from_dataset
from mspsf.validate.half_maximum import fwhm
from mspsf.validate.profiles import PlaneBins, bin_edges, cross_section
from mspsf.validate.radial_profiles import slab_weights

__all__ = [
    "TRANSPORT_KIND",
    "plane_fwhm",
    "plane_tallies",
    "plane_tallies_for_dataset",
    "transport_fwhm_for_dataset",
    "unsolved_reason",
]

TRANSPORT_KIND = "transport"
"""The store's kind of the transport solution's plane tallies."""
_FINE_RADIUS, _FINE_STEP = 4.0, 0.25  # mm: annuli of 0.25 mm up to 4 mm, 1 mm beyond
_SOLVED: dict[str, xr.Dataset] = {}
"""Plane tallies solved or loaded in this process by content key (the last ``_SOLVED_MAX``)."""
_SOLVED_MAX = 16
_HETEROGENEOUS = "the tank has a density grid; the transport solution is for a homogeneous slab"


def _r_edges(z: NDArray[np.float64], dy: float) -> NDArray[np.float64]:
    """Annulus edges (mm) covering every laser-plane bin of the z axis (rows of slab_weights sum to 1)."""
    dz = float(np.median(np.diff(z)))
    reach = math.ceil(math.hypot(float(np.abs(z).max()) + dz / 2.0, dy / 2.0)) + 1.0
    return np.concatenate([np.arange(0.0, _FINE_RADIUS, _FINE_STEP), np.arange(_FINE_RADIUS, reach + 0.5)])


def _solved_bins(x: NDArray[np.float64], z: NDArray[np.float64], distances: NDArray[np.float64]) -> slice:
    """The contiguous x bins (a slice) holding every bin the profiles at ``distances`` average."""
    dummy = np.zeros((z.size, x.size))
    lows, highs = [], []
    for d in distances:
        p = cross_section(dummy, x, z, float(d))
        if not p.ok:
            raise ValueError(f"distance = {d!r} mm: {p.reason}")
        lows.append(p.x_low)
        highs.append(p.x_high)
    return slice(int(np.searchsorted(x, min(lows))), int(np.searchsorted(x, max(highs))) + 1)


def plane_tallies(
    tank: Tank,
    max_angle: float | None,
    bins: PlaneBins,
    distances: ArrayLike,
    *,
    discretisation: TransportDiscretisation | None = None,
    store: Store | None = None,
) -> xr.Dataset:
    """The transport solution on laser-plane ``bins`` (mm), dims (z, x), per launched photon:
    ``fluence_scattered`` (1/mm^2), ``slice`` (1/mm^3, within ``max_angle`` rad of +x, first collisions in)
    on the x bins the profiles at ``distances`` average, for an infinite slab; ValueError for a density
    grid."""
    if tank.density is not None:
        raise ValueError(_HETEROGENEOUS)
    medium, length, dy = tank.medium, float(tank.length), float(bins.dy)
    xx, zz = np.asarray(bins.x, dtype=np.float64), np.asarray(bins.z, dtype=np.float64)
    solved = _solved_bins(xx, zz, np.atleast_1d(np.asarray(distances, dtype=np.float64)))
    x_edges = bin_edges(xx)[solved.start : solved.stop + 1]
    r_edges = _r_edges(zz, dy)
    disc = TransportDiscretisation.for_medium(medium) if discretisation is None else discretisation

    def solve() -> xr.Dataset:
        t = transport_tallies(medium, length, r_edges, x_edges, max_angle, disc)
        w = slab_weights(r_edges, zz, dy)
        dims = ("z", "x")
        return xr.Dataset(
            {
                "fluence_scattered": (dims, w @ t.radial_fluence[1], {"units": "1/mm^2"}),
                "slice": (dims, w @ t.radial_slice.sum(axis=0), {"units": "1/mm^3"}),
            },
            coords={"z": ("z", zz, {"units": "mm"}), "x": ("x", xx[solved], {"units": "mm"})},
        )

    description = {
        "medium": medium.to_dict(),
        "length": length,
        "max_angle": max_angle,
        "x_edges": x_edges.tolist(),
        "z": zz.tolist(),
        "dy": dy,
        "r_edges": r_edges.tolist(),
        "slab_weights": "closed form",  # were a midpoint rule (within 6e-6): solutions stored then are redone
        "discretisation": dataclasses.asdict(disc),
        "solver_revision": SOLVER_REVISION,
    }
    key = content_key(description)
    if key in _SOLVED:
        if store is not None and not store.has(TRANSPORT_KIND, key):
            store.save(TRANSPORT_KIND, key, _SOLVED[key])
        return _SOLVED[key]
    plane = solve() if store is None else store.get_or_compute(TRANSPORT_KIND, key, solve)
    _SOLVED[key] = plane
    while len(_SOLVED) > _SOLVED_MAX:
        _SOLVED.pop(next(iter(_SOLVED)))
    return plane


def _setting(ds: xr.Dataset) -> tuple[Tank, float | None]:
    """The tank and filter half-angle (rad; None: none) of a dataset; ValueError for a density grid."""
    tank = json.loads(ds.attrs["tank"]) if isinstance(ds.attrs["tank"], str) else dict(ds.attrs["tank"])
    if tank.get("density") is not None:
        raise ValueError(_HETEROGENEOUS)
    angle = float(ds.attrs["max_angle_deg"])
    return tank_from_dict(tank), None if math.isnan(angle) else math.radians(angle)


def plane_tallies_for_dataset(
    ds: xr.Dataset,
    distances: ArrayLike,
    *,
    medium: Medium | None = None,
    discretisation: TransportDiscretisation | None = None,
    store: Store | None = None,
) -> xr.Dataset:
    """:func:`plane_tallies` on a Monte Carlo dataset's bins, its tank's medium (or ``medium``)."""
    tank, max_angle = _setting(ds)
    if medium is not None:
        tank = dataclasses.replace(tank, medium=medium)
    bins = PlaneBins.of_dataset(ds)
    return plane_tallies(tank, max_angle, bins, distances, discretisation=discretisation, store=store)


def plane_fwhm(plane: xr.Dataset, distances: ArrayLike, variable: str) -> NDArray[np.float64]:
    """FWHM (mm) of a plane tally's ``variable`` at ``distances``, read like the Monte Carlo's; NaN: none."""
    profiles = profiles_from_dataset(plane, distances, variable=variable)[0]
    return np.array([fwhm(plane["z"].values, p).value for p in profiles.values])


def unsolved_reason(ds: xr.Dataset, distances: ArrayLike) -> str:
    """Why the transport solution cannot be read on a dataset's bins at ``distances`` (mm): a profile
    outside the tally, x bins beyond the tank, a density grid; empty when it can."""
    x, z = ds["x"].values.astype(np.float64), ds["z"].values.astype(np.float64)
    try:
        bins = _solved_bins(x, z, np.atleast_1d(np.asarray(distances, dtype=np.float64)))
    except ValueError as error:  # a profile the Monte Carlo cannot read either: its reason
        return str(error)
    edges = bin_edges(x)[bins.start : bins.stop + 1]
    try:
        length = _setting(ds)[0].length
    except ValueError as error:
        return str(error)
    if edges[0] < 0 or edges[-1] > length:
        return (
            f"the tally's x bins span {edges[0]:g} to {edges[-1]:g} mm, beyond the tank's 0 to {length:g} mm"
        )
    return ""


def transport_fwhm_for_dataset(
    ds: xr.Dataset,
    distances: ArrayLike,
    variable: str = "fluence_scattered",
    *,
    medium: Medium | None = None,
    discretisation: TransportDiscretisation | None = None,
    store: Store | None = None,
) -> NDArray[np.float64]:
    """Transport FWHM (mm) of ``"fluence_scattered"`` or ``"slice"`` at ``distances``, read like ``ds``'s."""
    tallies = plane_tallies_for_dataset(
        ds, distances, medium=medium, discretisation=discretisation, store=store
    )
    return plane_fwhm(tallies, distances, variable)
