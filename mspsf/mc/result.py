"""The result of a Monte Carlo run: tallies per launched photon, with the scene and provenance.

Every tally is normalised per launched photon (per unit launched power), so the average of
datasets from independent runs of equal size is the combined estimate. Lengths in mm.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from mspsf.mc.tallies import (
    ACC_ABSORBED,
    ACC_EVENTS,
    ACC_FACE,
    ACC_GAINED,
    ACC_KILLED,
    ACC_TRUNC_N,
    ACC_TRUNC_W,
    FACES,
    NO_FILTER,
    ResolvedGrid,
    TallyGrid,
)
from mspsf.scene import Beam, DensityGrid, Medium, Tank
from mspsf.version import code_version

__all__ = ["Fluence", "TallyNotComputed", "TankResult", "tank_from_dict"]


class TallyNotComputed(AttributeError):
    """A tally was read that the run did not request."""


class Fluence(NamedTuple):
    """Collision-estimator fluence in the laser plane, (z, x) grids in 1/mm^2 per unit launched power."""

    uncollided: np.ndarray
    scattered: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.uncollided + self.scattered


def tank_from_dict(data: dict[str, Any], density: DensityGrid | None = None) -> Tank:
    """Rebuild a Tank from :meth:`Tank.to_dict` output (the density grid passed separately)."""
    if data.get("density") is not None:
        if density is None:
            raise ValueError("the tank has a density grid, but none was given to rebuild it")
        if density.digest() != data["density"]["sha256"]:
            raise ValueError("density grid digest does not match the tank description")
    return Tank(
        medium=Medium.from_dict(data["medium"]),
        length=data["length"],
        width=data["width"],
        height=data["height"],
        beam=Beam(**data["beam"]),
        density=density,
    )


# name: (dims, units, long_name)
_VARIABLES: dict[str, tuple[tuple[str, ...], str, str]] = {
    "slice": (
        ("z", "x"),
        "1/mm^3",
        "weight stored at scattering events whose arrival direction is within max_angle of +x, "
        "laser plane |y| < dy/2, per launched photon per voxel volume",
    ),
    "slice_filters": (
        ("filter", "z", "x"),
        "1/mm^3",
        "as slice, once per direction filter of the filter coordinate (half-angle in degrees; 180 keeps "
        "every event), from the same photons",
    ),
    "fluence_uncollided": (
        ("z", "x"),
        "1/mm^2",
        "uncollided (first-flight) fluence in the laser plane per unit launched power, collision estimator",
    ),
    "fluence_scattered": (
        ("z", "x"),
        "1/mm^2",
        "scattered fluence in the laser plane per unit launched power, collision estimator",
    ),
    "axis": (
        ("x",),
        "1/mm^2",
        "fluence (uncollided + scattered) averaged over the cylinder r < axis_radius around the beam axis, "
        "per unit launched power",
    ),
    "axis_uncollided": (
        ("x",),
        "1/mm^2",
        "uncollided part of the axis fluence, per unit launched power",
    ),
    "radial_slice": (
        ("order", "r", "x"),
        "1/mm^3",
        "scattered weight at scattering events whose arrival direction is within max_angle of +x, per "
        "launched photon per annulus volume, collision score; order 0: first collisions, 1: second and later",
    ),
    "radial_fluence": (
        ("order", "r", "x"),
        "1/mm^2",
        "fluence per unit launched power in annuli around the beam axis, collision score (w / c at every "
        "collision); order 0: uncollided photons, 1: scattered at least once",
    ),
    "radial_slice_track_length": (
        ("order", "r", "x"),
        "1/mm^3",
        "as radial_slice, track-length score (b w per mm of filtered flight inside the bin)",
    ),
    "escaped": (("face",), "1", "fraction of the launched power leaving through each face"),
    "absorbed": ((), "1", "fraction of the launched power absorbed in the medium"),
    "roulette_balance": (
        (),
        "1",
        "weight removed by Russian roulette minus weight added to its survivors, per launched photon "
        "(expectation 0)",
    ),
    "truncated_photons": ((), "1", "photons stopped by the max_events guard"),
    "truncated_weight": ((), "1", "weight of the truncated photons per launched photon"),
    "events": ((), "1", "total number of scattering events"),
    "side_view": (
        ("view_z", "view_x"),
        "1/(mm^2 sr)",
        "radiance seen by an orthographic camera at +y looking along -y, per unit launched power "
        "(next-event estimation with transmittance to the y = width/2 wall)",
    ),
}


@dataclass(eq=False)
class TankResult:
    """Tallies of one run of :func:`mspsf.mc.simulate`, normalised per launched photon.

    Attributes (mm, 1/mm; all per launched photon / unit launched power)
    ----------
    slice : ndarray (z, x)
        The paper's estimator: weight stored at every scattering event (the weight after the
        event's absorption, i.e. the scattered weight) whose photon arrived with a direction within
        ``max_angle`` of +x, in the laser plane ``|y| < dy/2``, per voxel volume (1/mm^3).
    slice_filters : ndarray (filter, z, x)
        ``slice`` once per half-angle of ``filter_angles`` (None: every event), from the same photons.
    fluence : Fluence
        Collision-estimator fluence (weight / c_major per voxel volume, at every tentative
        collision) in the laser plane, split into ``uncollided`` (before the first scattering) and
        ``scattered`` parts (1/mm^2).
    axis, axis_uncollided : ndarray (x)
        The same fluence estimator averaged over the cylinder ``r < axis_radius`` around the beam
        axis (1/mm^2): the energy density along the axis, for attenuation fits.
    escaped : dict face -> float
        Fraction of the launched power leaving through each face (``FACES``).
    absorbed, roulette_balance : float
        Absorbed fraction; weight removed by roulette minus weight given to its survivors.
        ``sum(escaped) + absorbed + roulette_balance + truncated_weight == 1`` to float rounding.
    side_view : ndarray (view_z, view_x)
        Radiance (1/(mm^2 sr)) on an orthographic camera at +y looking along -y.
    radial_slice, radial_fluence : ndarray (order, r, x)
        The filtered scattering-event density (1/mm^3, the quantity of ``slice``) and the fluence
        (1/mm^2) in annuli around the beam axis, per annulus volume, collision score; order 0 is the
        uncollided flight (its events are the first collisions), order 1 everything after the first
        scattering. ``radial_slice_track_length`` is ``radial_slice`` with the track-length score.
    events, truncated_photons, truncated_weight : always recorded.
    seconds : float
        Wall-clock time of the run.
    """

    tank: Tank
    photons: int
    seed: int
    backend: str
    max_angle: float | None
    tallies: frozenset[str]
    grid: ResolvedGrid
    seconds: float
    events: int
    truncated_photons: int
    truncated_weight: float
    arrays: dict[str, Any] = field(default_factory=dict)
    max_events: int | None = None
    roulette: float | None = None
    batch_size: int | None = None
    code_version: str = field(default_factory=code_version)
    filter_angles: tuple[float | None, ...] = ()

    # ------------------------------------------------------------------ access
    def _get(self, tally: str, key: str) -> Any:
        if tally not in self.tallies:
            raise TallyNotComputed(
                f"tally {tally!r} was not requested in this run "
                f"(requested: {', '.join(sorted(self.tallies))}); "
                f"pass tallies=[..., {tally!r}] to simulate"
            )
        return self.arrays[key]

    @property
    def slice(self) -> np.ndarray:
        return self._get("slice", "slice")

    @property
    def slice_filters(self) -> np.ndarray:
        return self._get("slice_filters", "slice_filters")

    @property
    def fluence(self) -> Fluence:
        return Fluence(self._get("fluence", "fluence_uncollided"), self._get("fluence", "fluence_scattered"))

    @property
    def axis(self) -> np.ndarray:
        return self._get("axis", "axis")

    @property
    def axis_uncollided(self) -> np.ndarray:
        return self._get("axis", "axis_uncollided")

    @property
    def escaped(self) -> dict[str, float]:
        return dict(zip(FACES, (float(v) for v in self._get("escape", "escaped")), strict=True))

    @property
    def absorbed(self) -> float:
        return float(self._get("escape", "absorbed"))

    @property
    def roulette_balance(self) -> float:
        return float(self._get("escape", "roulette_balance"))

    @property
    def side_view(self) -> np.ndarray:
        return self._get("side_view", "side_view")

    @property
    def radial_fluence(self) -> np.ndarray:
        return self._get("radial", "radial_fluence")

    @property
    def radial_slice(self) -> np.ndarray:
        return self._get("radial", "radial_slice")

    @property
    def radial_slice_track_length(self) -> np.ndarray:
        return self._get("radial_track_length", "radial_slice_track_length")

    @property
    def events_per_photon(self) -> float:
        return self.events / self.photons

    @property
    def x(self) -> np.ndarray:
        """Centres of the x bins (mm)."""
        return self.grid.x

    @property
    def z(self) -> np.ndarray:
        """Centres of the z bins (mm)."""
        return self.grid.z

    def __repr__(self) -> str:
        return (
            f"TankResult(photons={self.photons}, seed={self.seed}, backend={self.backend!r}, "
            f"tallies={sorted(self.tallies)}, events={self.events}, truncated={self.truncated_photons}, "
            f"seconds={self.seconds:.3g})"
        )

    # ------------------------------------------------------------------ building
    @classmethod
    def from_sums(
        cls,
        tank: Tank,
        photons: int,
        seed: int,
        max_angle: float | None,
        config: Any,
        sums: dict[str, np.ndarray],
        seconds: float,
        c_major: float,
    ) -> TankResult:
        """Normalise the engine's raw per-run sums (float64) into a result."""
        grid: ResolvedGrid = config.grid
        n = float(photons)
        acc = sums["acc"]
        arrays: dict[str, Any] = {}
        inv_c = 1.0 / c_major if c_major > 0 else 0.0
        plane = grid.nz * grid.nx
        if "slice" in config.tallies:
            arrays["slice"] = sums["slice"].reshape(grid.nz, grid.nx) / (n * grid.voxel_volume)
        filter_angles = tuple(config.filter_angles) if "slice_filters" in config.tallies else ()
        if filter_angles:
            shape_filters = (len(filter_angles), grid.nz, grid.nx)
            arrays["slice_filters"] = sums["slice_filters"].reshape(shape_filters) / (n * grid.voxel_volume)
        if "fluence" in config.tallies:
            f = sums["fluence"] * inv_c / (n * grid.voxel_volume)
            arrays["fluence_uncollided"] = f[:plane].reshape(grid.nz, grid.nx)
            arrays["fluence_scattered"] = f[plane:].reshape(grid.nz, grid.nx)
        if "axis" in config.tallies:
            f = sums["axis"] * inv_c / (n * grid.axis_volume)
            arrays["axis_uncollided"] = f[: grid.nx]
            arrays["axis"] = f[: grid.nx] + f[grid.nx :]
        volumes = grid.annulus_volumes[np.newaxis, :, np.newaxis] * n
        shape = (2, grid.nr, grid.nx)
        if "radial" in config.tallies:
            arrays["radial_slice"] = sums["radial_slice"].reshape(shape) / volumes
            arrays["radial_fluence"] = sums["radial_fluence"].reshape(shape) * inv_c / volumes
        if "radial_track_length" in config.tallies:
            arrays["radial_slice_track_length"] = sums["radial_slice_track_length"].reshape(shape) / volumes
        if "side_view" in config.tallies:
            arrays["side_view"] = sums["side_view"].reshape(grid.nvz, grid.nvx) / (
                n * grid.view_dx * grid.view_dz
            )
        if "escape" in config.tallies:
            arrays["escaped"] = acc[ACC_FACE : ACC_FACE + len(FACES)] / n
            arrays["absorbed"] = acc[ACC_ABSORBED] / n
            arrays["roulette_balance"] = (acc[ACC_KILLED] - acc[ACC_GAINED]) / n
        return cls(
            tank=tank,
            photons=photons,
            seed=seed,
            backend=config.backend,
            max_angle=max_angle,
            tallies=frozenset(config.tallies),
            grid=grid,
            seconds=seconds,
            events=int(acc[ACC_EVENTS]),
            truncated_photons=int(acc[ACC_TRUNC_N]),
            truncated_weight=float(acc[ACC_TRUNC_W] / n),
            arrays=arrays,
            max_events=config.max_events,
            roulette=config.roulette,
            batch_size=config.batch_size,
            filter_angles=filter_angles,
        )

    # ------------------------------------------------------------------ xarray
    def to_dataset(self, include_density: bool = True):
        """The result as an :class:`xarray.Dataset` (coordinates in mm, units on every variable).

        Data variables are those of the requested tallies (see the module's ``_VARIABLES``), plus
        ``events``, ``truncated_photons`` and ``truncated_weight``; with a heterogeneous tank (and
        ``include_density``) also ``density`` (the grid, so :meth:`from_dataset` can rebuild the
        tank). Attributes: ``tank`` (JSON of ``tank.to_dict()``), ``photons``, ``seed``,
        ``backend``, ``code_version``, ``max_angle_deg`` (NaN: no filter), ``seconds``, ``dx_mm``,
        ``dy_mm``, ``dz_mm``, ``tallies`` and the run's other settings.
        """
        import xarray as xr

        g = self.grid
        coords: dict[str, Any] = {
            "x": ("x", g.x, {"units": "mm", "long_name": "bin centre along the beam"}),
            "z": ("z", g.z, {"units": "mm", "long_name": "lateral bin centre in the laser plane"}),
            "face": ("face", list(FACES), {"long_name": "tank face (x- is the entry face x = 0)"}),
        }
        if self.tallies & {"radial", "radial_track_length"}:
            coords["r"] = (
                "r",
                g.r,
                {"units": "mm", "long_name": "annulus centre, distance from the beam axis"},
            )
            coords["order"] = (
                "order",
                [0, 1],
                {"long_name": "0: photon not yet scattered (its events are first collisions); 1: scattered"},
            )
        if self.filter_angles:
            coords["filter"] = (
                "filter",
                [NO_FILTER if angle is None else float(angle) for angle in self.filter_angles],
                {"units": "degree", "long_name": "direction filter's half-angle about +x (180: no filter)"},
            )
        if "side_view" in self.tallies:
            coords["view_x"] = ("view_x", g.view_x, {"units": "mm", "long_name": "side-view pixel centre, x"})
            coords["view_z"] = ("view_z", g.view_z, {"units": "mm", "long_name": "side-view pixel centre, z"})
        values: dict[str, Any] = dict(self.arrays)
        values["events"] = np.int64(self.events)
        values["truncated_photons"] = np.int64(self.truncated_photons)
        values["truncated_weight"] = np.float64(self.truncated_weight)
        data_vars = {}
        for name, (dims, units, long_name) in _VARIABLES.items():
            if name in values:
                data_vars[name] = (dims, np.asarray(values[name]), {"units": units, "long_name": long_name})
        if self.tank.density is not None and include_density:
            data_vars["density"] = (
                ("density_x", "density_y", "density_z"),
                np.asarray(self.tank.density.values),
                {"units": "1", "long_name": "density grid rho (cell-centred over the tank)"},
            )
        attrs = {
            "title": "mspsf photon Monte Carlo tallies",
            "tank": json.dumps(self.tank.to_dict(), sort_keys=True),
            "photons": int(self.photons),
            "seed": int(self.seed),
            "backend": self.backend,
            "code_version": self.code_version,
            "max_angle_deg": float("nan") if self.max_angle is None else float(self.max_angle),
            "seconds": float(self.seconds),
            "dx_mm": float(g.dx),
            "dy_mm": float(g.dy),
            "dz_mm": float(g.dz),
            "axis_radius_mm": float(g.axis_radius),
            "view_dx_mm": float(g.view_dx),
            "view_dz_mm": float(g.view_dz),
            "dr_mm": float(g.dr),
            "nr": int(g.nr),
            "tallies": ",".join(sorted(self.tallies)),
            "max_events": -1 if self.max_events is None else int(self.max_events),
            "roulette": float("nan") if self.roulette is None else float(self.roulette),
            "batch_size": -1 if self.batch_size is None else int(self.batch_size),
            "normalisation": "per launched photon (unit launched power)",
        }
        return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)

    @classmethod
    def from_dataset(cls, ds) -> TankResult:
        """Rebuild a result from :meth:`to_dataset` output (e.g. after ``xarray.open_dataset``)."""
        attrs = ds.attrs
        density = DensityGrid(ds["density"].values) if "density" in ds else None
        tank = tank_from_dict(json.loads(attrs["tank"]), density)
        tallies = frozenset(t for t in str(attrs.get("tallies", "")).split(",") if t)
        g = TallyGrid()
        nvx = ds.sizes.get("view_x", 0)
        nvz = ds.sizes.get("view_z", 0)
        view_dx = float(attrs.get("view_dx_mm", g.view_dx))
        view_dz = float(attrs.get("view_dz_mm", g.view_dz))
        if not nvx:
            nvx = max(1, round(tank.length / view_dx))
            nvz = 2 * max(0, math.floor(tank.height / 2 / view_dz - 0.5 + 1e-9)) + 1
        grid = ResolvedGrid(
            nx=ds.sizes["x"],
            dx=float(attrs["dx_mm"]),
            nz=ds.sizes["z"],
            dz=float(attrs["dz_mm"]),
            dy=float(attrs["dy_mm"]),
            axis_radius=float(attrs.get("axis_radius_mm", g.axis_radius)),
            nvx=int(nvx),
            view_dx=view_dx,
            nvz=int(nvz),
            view_dz=view_dz,
            nr=int(attrs.get("nr", 1)),
            dr=float(attrs.get("dr_mm", g.dr)),
        )
        arrays = {
            name: ds[name].values
            for name in _VARIABLES
            if name in ds and name not in ("events", "truncated_photons", "truncated_weight")
        }
        max_angle = float(attrs["max_angle_deg"])
        filters = ds["filter"].values if "filter" in ds.coords else ()
        roulette = float(attrs.get("roulette", float("nan")))
        max_events = int(attrs.get("max_events", -1))
        batch_size = int(attrs.get("batch_size", -1))
        return cls(
            tank=tank,
            photons=int(attrs["photons"]),
            seed=int(attrs["seed"]),
            backend=str(attrs["backend"]),
            max_angle=None if math.isnan(max_angle) else max_angle,
            tallies=tallies,
            grid=grid,
            seconds=float(attrs["seconds"]),
            events=round(float(ds["events"].values)),
            truncated_photons=round(float(ds["truncated_photons"].values)),
            truncated_weight=float(ds["truncated_weight"].values),
            arrays=arrays,
            max_events=None if max_events < 0 else max_events,
            roulette=None if math.isnan(roulette) else roulette,
            batch_size=None if batch_size < 0 else batch_size,
            code_version=str(attrs["code_version"]),
            filter_angles=tuple(None if angle == NO_FILTER else float(angle) for angle in filters),
        )
