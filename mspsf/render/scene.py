"""What the renderer draws: a medium over a box, lights, a perspective camera, black occluders.

All objects are frozen and validated when built (a bad value raises :class:`ValueError` naming the
parameter, its value and the valid range). Lengths in mm, coefficients in 1/mm, angles in degrees.
World coordinates are free (not the tank's beam frame); z is "up" by convention of the scenes.

The medium fills the axis-aligned box ``[box_min, box_max]``: homogeneous with the coefficients of
``medium``, or heterogeneous with local coefficients ``medium.absorption * rho`` and
``medium.scattering * rho`` for a :class:`mspsf.scene.DensityGrid` ``rho`` spanning the box
(nearest-voxel lookup, as in :mod:`mspsf.scene`). Outside the box is vacuum. Occluders are opaque
axis-aligned boxes that reflect nothing (black): they block light and camera rays, so a reference
path tracer sees exactly the same light paths.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mspsf.scene import DensityGrid, Medium, check_finite_nonnegative, check_positive

__all__ = [
    "Camera",
    "DirectionalLight",
    "Occluder",
    "PointLight",
    "RenderScene",
    "SpotLight",
    "light_directions",
]


def _vec3(name: str, value: Any) -> tuple[float, float, float]:
    try:
        array = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a 3-vector; valid: 3 finite numbers (mm)") from None
    if array.size != 3 or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} = {value!r} is not a 3-vector of finite numbers; valid: 3 finite numbers")
    return (float(array[0]), float(array[1]), float(array[2]))


def _unit(name: str, value: Any) -> tuple[float, float, float]:
    v = np.array(_vec3(name, value))
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise ValueError(f"{name} = {value!r} has zero length; valid: a nonzero 3-vector")
    return tuple(float(x) for x in v / norm)  # type: ignore[return-value]


@dataclass(frozen=True)
class PointLight:
    """An isotropic point light of radiant ``intensity`` (W/sr) at ``position`` (mm).

    ``reference_radius`` (mm, >= 0): the Mitsuba reference replaces the point by a sphere of this
    radius emitting the same power (radiance ``intensity / (pi r^2)``), because a point light inside
    a medium gives volpath infinite variance; the PSF renderer treats the light as a point for the
    scattering and draws the sphere where the camera sees it directly. 0: a true point light.
    """

    position: tuple[float, float, float]
    intensity: float = 1.0
    reference_radius: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3("light position", self.position))
        object.__setattr__(self, "intensity", check_positive("light intensity", self.intensity, "W/sr"))
        r = check_finite_nonnegative("light reference_radius", self.reference_radius, "mm")
        object.__setattr__(self, "reference_radius", r)

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "point",
            "position": list(self.position),
            "intensity": self.intensity,
            "reference_radius": self.reference_radius,
        }


@dataclass(frozen=True)
class SpotLight:
    """A spot light at ``position`` pointing at ``target`` (mm), as Mitsuba's ``spot`` emitter.

    Radiant intensity ``intensity`` (W/sr) on the axis; full within ``beam_width`` degrees of the
    axis, falling linearly in angle to 0 at ``cutoff_angle`` (0 < beam_width < cutoff_angle < 90).
    """

    position: tuple[float, float, float]
    target: tuple[float, float, float]
    intensity: float = 1.0
    cutoff_angle: float = 20.0
    beam_width: float = 15.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec3("spot position", self.position))
        object.__setattr__(self, "target", _vec3("spot target", self.target))
        _unit("spot direction (target - position)", np.subtract(self.target, self.position))
        object.__setattr__(self, "intensity", check_positive("spot intensity", self.intensity, "W/sr"))
        cutoff = check_positive("spot cutoff_angle", self.cutoff_angle, "deg")
        width = check_positive("spot beam_width", self.beam_width, "deg")
        if not cutoff < 90.0:
            raise ValueError(f"spot cutoff_angle = {self.cutoff_angle!r} deg; valid range: 0 < cutoff < 90")
        if not width < cutoff:
            raise ValueError(
                f"spot beam_width = {self.beam_width!r} deg; valid range: 0 < beam_width < cutoff_angle "
                f"= {cutoff}"
            )
        object.__setattr__(self, "cutoff_angle", cutoff)
        object.__setattr__(self, "beam_width", width)

    @property
    def direction(self) -> tuple[float, float, float]:
        return _unit("spot direction", np.subtract(self.target, self.position))

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "spot",
            "position": list(self.position),
            "target": list(self.target),
            "intensity": self.intensity,
            "cutoff_angle": self.cutoff_angle,
            "beam_width": self.beam_width,
        }


@dataclass(frozen=True)
class DirectionalLight:
    """A distant light travelling along ``direction`` with ``irradiance`` (W/mm^2) normal to it."""

    direction: tuple[float, float, float]
    irradiance: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "direction", _unit("light direction", self.direction))
        object.__setattr__(self, "irradiance", check_positive("light irradiance", self.irradiance, "W/mm^2"))

    def to_dict(self) -> dict[str, Any]:
        return {"type": "directional", "direction": list(self.direction), "irradiance": self.irradiance}


Light = PointLight | SpotLight | DirectionalLight


def light_directions(light: Light, points: np.ndarray) -> np.ndarray:
    """The unit direction (3 x ...) in which ``light``'s unscattered light travels at ``points``
    (3 x ..., mm): its direction for a directional light, away from the light's position otherwise."""
    points = np.asarray(points, np.float64)
    shape = (3,) + (1,) * (points.ndim - 1)
    if isinstance(light, DirectionalLight):
        return np.broadcast_to(np.reshape(light.direction, shape), points.shape).copy()
    away = points - np.reshape(light.position, shape)
    return away / np.maximum(np.linalg.norm(away, axis=0), 1e-12)


@dataclass(frozen=True)
class Occluder:
    """An opaque black axis-aligned box ``[min, max]`` (mm): blocks light, reflects nothing."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]

    def __post_init__(self) -> None:
        lo, hi = _vec3("occluder min", self.min), _vec3("occluder max", self.max)
        if not all(a < b for a, b in zip(lo, hi, strict=True)):
            raise ValueError(f"occluder min = {lo} is not below max = {hi} on every axis; valid: min < max")
        object.__setattr__(self, "min", lo)
        object.__setattr__(self, "max", hi)

    def to_dict(self) -> dict[str, Any]:
        return {"min": list(self.min), "max": list(self.max)}


@dataclass(frozen=True)
class Camera:
    """A pinhole perspective camera at ``origin`` looking at ``target`` (mm), ``fov`` degrees across x.

    ``width`` x ``height`` pixels; the image's first row is the top. Same convention as Mitsuba's
    ``perspective`` sensor with ``fov_axis = "x"`` and a box pixel filter.
    """

    origin: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov: float = 40.0
    width: int = 64
    height: int = 64

    def __post_init__(self) -> None:
        object.__setattr__(self, "origin", _vec3("camera origin", self.origin))
        object.__setattr__(self, "target", _vec3("camera target", self.target))
        object.__setattr__(self, "up", _unit("camera up", self.up))
        forward = np.array(_unit("camera direction (target - origin)", np.subtract(self.target, self.origin)))
        if np.linalg.norm(np.cross(forward, self.up)) < 1e-6:
            raise ValueError(f"camera up = {self.up} is parallel to the view direction; valid: not parallel")
        fov = check_positive("camera fov", self.fov, "deg")
        if not fov < 180.0:
            raise ValueError(f"camera fov = {self.fov!r} deg; valid range: 0 < fov < 180")
        object.__setattr__(self, "fov", fov)
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= 16384:
                raise ValueError(f"camera {name} = {value!r}; valid: an integer from 1 to 16384 pixels")
            object.__setattr__(self, name, int(value))

    def frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, true up, forward) unit vectors; the image plane spans tan(fov/2) along right."""
        forward = np.subtract(self.target, self.origin)
        forward = forward / np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        return right, up, forward

    def directions(self, px: np.ndarray, py: np.ndarray) -> np.ndarray:
        """Unit directions (... x 3) of the rays through image-plane positions ``px``, ``py`` (pixels: x
        right from the left edge, y down from the top), as :meth:`mspsf.render.kernels.Kernels.camera_rays`
        casts them."""
        right, up, forward = self.frame()
        tx = math.tan(math.radians(self.fov) / 2)
        sx = (2.0 * np.asarray(px, np.float64) / self.width - 1.0) * tx
        sy = (1.0 - 2.0 * np.asarray(py, np.float64) / self.height) * tx * self.height / self.width
        d = forward + right * sx[..., None] + up * sy[..., None]
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def to_dict(self) -> dict[str, Any]:
        return {
            "origin": list(self.origin),
            "target": list(self.target),
            "up": list(self.up),
            "fov": self.fov,
            "width": self.width,
            "height": self.height,
        }


@dataclass(frozen=True, eq=False)
class RenderScene:
    """A medium over the box ``[box_min, box_max]`` (mm), lights, a camera and black occluders.

    >>> from mspsf.scene import HenyeyGreenstein
    >>> s = RenderScene(Medium(0.001, 0.01, HenyeyGreenstein(0.9)), (0, 0, 0), (100, 100, 100),
    ...                 lights=(PointLight((50, 50, 50)),), camera=Camera((50, -200, 50), (50, 50, 50)))
    >>> s.size
    (100.0, 100.0, 100.0)
    """

    medium: Medium
    box_min: tuple[float, float, float]
    box_max: tuple[float, float, float]
    lights: tuple[Light, ...]
    camera: Camera
    density: DensityGrid | None = None
    occluders: tuple[Occluder, ...] = field(default_factory=tuple)
    name: str = "scene"

    def __post_init__(self) -> None:
        if not isinstance(self.medium, Medium):
            raise ValueError(f"medium = {self.medium!r} is not a Medium; valid: mspsf.scene.Medium")
        g = self.medium.phase.mean_cosine
        if g < 0:
            raise ValueError(
                f"phase g = {g!r}; valid for the renderer: 0 <= g < 1 (its forward part and P_MS assume "
                "forward scattering)"
            )
        lo, hi = _vec3("box_min", self.box_min), _vec3("box_max", self.box_max)
        if not all(a < b for a, b in zip(lo, hi, strict=True)):
            raise ValueError(f"box_min = {lo} is not below box_max = {hi} on every axis; valid: min < max")
        object.__setattr__(self, "box_min", lo)
        object.__setattr__(self, "box_max", hi)
        lights = tuple(self.lights) if not isinstance(self.lights, Light.__args__) else (self.lights,)
        if not lights:
            raise ValueError("lights = () is empty; valid: at least one light")
        for light in lights:
            if not isinstance(light, (PointLight, SpotLight, DirectionalLight)):
                raise ValueError(f"light = {light!r} is not a PointLight, SpotLight or DirectionalLight")
        object.__setattr__(self, "lights", lights)
        if not isinstance(self.camera, Camera):
            raise ValueError(f"camera = {self.camera!r} is not a Camera")
        if self.density is not None and not isinstance(self.density, DensityGrid):
            object.__setattr__(self, "density", DensityGrid(self.density))
        occluders = tuple(self.occluders)
        for occ in occluders:
            if not isinstance(occ, Occluder):
                raise ValueError(f"occluder = {occ!r} is not an Occluder")
        object.__setattr__(self, "occluders", occluders)
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"scene name = {self.name!r}; valid: a nonempty string")

    @property
    def size(self) -> tuple[float, float, float]:
        return tuple(b - a for a, b in zip(self.box_min, self.box_max, strict=True))  # type: ignore[return-value]

    @property
    def diagonal(self) -> float:
        return math.sqrt(sum(s * s for s in self.size))

    @property
    def max_density(self) -> float:
        return 1.0 if self.density is None else self.density.maximum

    def density_array(self) -> np.ndarray:
        """The density grid's values (a 1x1x1 grid of ones if homogeneous), float64, read-only."""
        if self.density is None:
            return np.ones((1, 1, 1))
        return self.density.values

    def to_dict(self) -> dict[str, Any]:
        data: dict[str, Any] = {
            "name": self.name,
            "medium": self.medium.to_dict(),
            "box_min": list(self.box_min),
            "box_max": list(self.box_max),
            "lights": [light.to_dict() for light in self.lights],
            "camera": self.camera.to_dict(),
            "occluders": [o.to_dict() for o in self.occluders],
            "density": None,
        }
        if self.density is not None:
            data["density"] = {"shape": list(self.density.shape), "sha256": self.density.digest()}
        return data

    def digest(self) -> str:
        """SHA-256 of :meth:`to_dict`, for caching references."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()
