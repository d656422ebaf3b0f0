"""Procedural, deterministic scenes analogous to the paper's Figs. 10-14 (no downloads).

Every builder takes the image size and a grid resolution and returns a
:class:`~mspsf.render.scene.RenderScene`; densities come from fixed formulas and a fixed numpy seed.
Lengths in mm, coefficients in 1/mm.

- ``room`` (Fig. 10): a 1 m room of thin homogeneous haze (optical depth 0.5 across, HG g = 0.9) with
  a small light (reference sphere 15 mm) and a black table; the camera is inside the medium.
- ``haze``: the same room at 1/250 of the density (optical depth 0.0022 across), where multiple
  scattering is negligible and the renderer skips it. Its reference draws the light as a 2 mm sphere:
  the room's 15 mm sphere made the haze's single scattering 2.2 % dark against the point light
  (4.6 % in the brightest 1 % of pixels), and volpath is not noisier with the smaller one here.
- ``spot`` (Fig. 14): a spotlight above the box (outside the medium, so that volpath converges)
  shining down into a homogeneous medium (optical depth 2 across) onto a black block; camera outside;
  a second spot above it aims up, away from the medium (the renderer skips it).
- ``cloud`` (Fig. 11): a cumulus-like sum of Gaussian puffs (largest optical depth across
  20, albedo 0.99), lit by the sun (directional light).
- ``plume`` (Fig. 12): a rising smoke plume widening with height, with a sinuous drift and
  turbulence-like modulation (largest optical depth across 3), lit from the side by a point light.
- ``enclosure`` (Fig. 13): a Cornell-like box (black walls: the medium box seen through an open
  front) with an inhomogeneous medium (denser at the bottom, plus noise; optical depth across up
  to 1.8) and a light inside it (reference sphere 12 mm) above a black block.

Not in :data:`SCENES`: :func:`homogeneous_cube`, a dense homogeneous cube for checking the model
without heterogeneity (``studies/homogeneous_cubes.py``, ``tests/render/test_render_homogeneous.py``),
and :func:`thin_box`, a thin box near a small light (``tests/render/test_render_ms_bounds.py``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy import ndimage

from mspsf.render.scene import Camera, DirectionalLight, Occluder, PointLight, RenderScene, SpotLight
from mspsf.scene import DensityGrid, HenyeyGreenstein, Medium, check_positive

__all__ = ["SCENES", "build_scene", "homogeneous_cube"]


def _coords(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = (np.arange(n) + 0.5) / n  # cell centres in [0, 1]
    return np.meshgrid(x, x, x, indexing="ij")


def _noise(n: int, seed: int, smooth: float) -> np.ndarray:
    """Smooth deterministic noise in [-1, 1] (blurred white noise, fixed seed)."""
    rng = np.random.default_rng(seed)
    field = ndimage.gaussian_filter(rng.standard_normal((n, n, n)), smooth * n, mode="wrap")
    return field / max(np.abs(field).max(), 1e-12)


def _room(medium: Medium, name: str, width: int, height: int, light_radius: float) -> RenderScene:
    light = PointLight((500.0, 600.0, 700.0), intensity=1.0e5, reference_radius=light_radius)
    return RenderScene(
        medium,
        (0.0, 0.0, 0.0),
        (1000.0, 1000.0, 1000.0),
        lights=(light,),
        camera=Camera((500.0, 30.0, 450.0), (500.0, 600.0, 600.0), fov=70.0, width=width, height=height),
        occluders=(Occluder((350.0, 450.0, 380.0), (650.0, 750.0, 420.0)),),
        name=name,
    )


def room(width: int = 64, height: int = 64, resolution: int = 32) -> RenderScene:
    medium = Medium(absorption=0.00005, scattering=0.0005, phase=HenyeyGreenstein(0.9))
    return _room(medium, "room", width, height, light_radius=15.0)


def haze(width: int = 64, height: int = 64, resolution: int = 32) -> RenderScene:
    medium = Medium(absorption=0.0000002, scattering=0.000002, phase=HenyeyGreenstein(0.9))
    return _room(medium, "haze", width, height, light_radius=2.0)


def spot(width: int = 64, height: int = 64, resolution: int = 32) -> RenderScene:
    medium = Medium(absorption=0.0005, scattering=0.004, phase=HenyeyGreenstein(0.8))
    return RenderScene(
        medium,
        (0.0, 0.0, 0.0),
        (500.0, 500.0, 500.0),
        lights=(
            SpotLight((250.0, 250.0, 560.0), (250.0, 250.0, 0.0), 2.0e5, cutoff_angle=25.0, beam_width=18.0),
            SpotLight((250.0, 250.0, 600.0), (250.0, 250.0, 2000.0), 1.0e5),  # aimed away: reaches no medium
        ),
        camera=Camera((250.0, -700.0, 260.0), (250.0, 250.0, 240.0), fov=45.0, width=width, height=height),
        occluders=(Occluder((200.0, 200.0, 0.0), (300.0, 300.0, 120.0)),),
        name="spot",
    )


def cloud(width: int = 64, height: int = 64, resolution: int = 32) -> RenderScene:
    n = resolution
    X, Y, Z = _coords(n)
    rng = np.random.default_rng(11)
    rho = np.zeros((n, n, n))
    for _ in range(14):
        c = np.array([0.5, 0.5, 0.42]) + rng.normal(0, [0.14, 0.14, 0.07])
        r = rng.uniform(0.09, 0.17)
        rho += np.exp(-((X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2) / (2 * r * r))
    rho *= np.clip(1.0 + 0.35 * _noise(n, 12, 0.04), 0, None)
    rho = np.clip(rho - 0.25, 0, None)
    rho /= rho.max()
    size = 1000.0
    medium = Medium(absorption=0.0005, scattering=0.0495, phase=HenyeyGreenstein(0.85))  # max tau 20
    return RenderScene(
        medium,
        (0.0, 0.0, 0.0),
        (size, size, size),
        density=DensityGrid(rho),
        lights=(DirectionalLight((0.4, 0.3, -0.87), irradiance=1.0),),
        camera=Camera((500.0, -1600.0, 450.0), (500.0, 500.0, 450.0), fov=40.0, width=width, height=height),
        name="cloud",
    )


def plume(width: int = 64, height: int = 64, resolution: int = 32) -> RenderScene:
    n = resolution
    X, Y, Z = _coords(n)
    cx = 0.5 + 0.08 * np.sin(2 * np.pi * 1.3 * Z)
    cy = 0.5 + 0.05 * np.cos(2 * np.pi * 0.9 * Z)
    radius = 0.04 + 0.16 * Z
    core = np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * radius**2))
    rho = core * (0.6 + 0.4 * _noise(n, 21, 0.03)) * np.clip(1.2 - Z, 0, 1) / (1 + 3 * Z)
    rho = np.clip(rho, 0, None)
    rho /= rho.max()
    medium = Medium(absorption=0.006, scattering=0.036, phase=HenyeyGreenstein(0.7))  # max tau 3
    return RenderScene(
        medium,
        (0.0, 0.0, 0.0),
        (500.0, 500.0, 1000.0),
        density=DensityGrid(rho),
        lights=(PointLight((900.0, 100.0, 500.0), intensity=4.0e5),),
        camera=Camera((250.0, -1400.0, 500.0), (250.0, 250.0, 500.0), fov=45.0, width=width, height=height),
        name="plume",
    )


def enclosure(width: int = 64, height: int = 64, resolution: int = 32) -> RenderScene:
    n = resolution
    _, _, Z = _coords(n)
    rho = np.exp(-2.5 * Z) * np.clip(1.0 + 0.6 * _noise(n, 31, 0.05), 0.05, None)
    rho /= rho.max()
    medium = Medium(absorption=0.0005, scattering=0.004, phase=HenyeyGreenstein(0.6))
    t = 10.0  # wall thickness, mm; walls sit just outside the medium box
    walls = (
        Occluder((-t, -t, -t), (500.0 + t, 500.0 + t, 0.0)),  # floor
        Occluder((-t, -t, 500.0), (500.0 + t, 500.0 + t, 500.0 + t)),  # ceiling
        Occluder((-t, -t, 0.0), (0.0, 500.0 + t, 500.0)),  # left
        Occluder((500.0, -t, 0.0), (500.0 + t, 500.0 + t, 500.0)),  # right
        Occluder((0.0, 500.0, 0.0), (500.0, 500.0 + t, 500.0)),  # back
        Occluder((150.0, 220.0, 0.0), (260.0, 330.0, 200.0)),  # a tall block
    )
    return RenderScene(
        medium,
        (0.0, 0.0, 0.0),
        (500.0, 500.0, 500.0),
        density=DensityGrid(rho),
        lights=(PointLight((330.0, 260.0, 430.0), intensity=5.0e4, reference_radius=12.0),),
        camera=Camera((250.0, -650.0, 250.0), (250.0, 250.0, 250.0), fov=40.0, width=width, height=height),
        occluders=walls,
        name="enclosure",
    )


def homogeneous_cube(optical_depth: float, g: float, width: int = 64) -> RenderScene:
    """A 1000 mm cube of homogeneous medium, ``optical_depth`` across (albedo 0.99, HG ``g``), lit by the
    cloud's sun and seen face-on from the cloud's camera (``width`` x ``width`` pixels): a dense scene
    without heterogeneity, for checking the model alone (not in :data:`SCENES`)."""
    check_positive("optical_depth", optical_depth)
    c = optical_depth / 1000.0
    return RenderScene(
        Medium(absorption=0.01 * c, scattering=0.99 * c, phase=HenyeyGreenstein(g)),
        (0.0, 0.0, 0.0),
        (1000.0, 1000.0, 1000.0),
        lights=(DirectionalLight((0.4, 0.3, -0.87), irradiance=1.0),),
        camera=Camera((500.0, -1600.0, 450.0), (500.0, 500.0, 450.0), fov=55.0, width=width, height=width),
        name=f"cube tau {optical_depth:g}, g {g:g}",
    )


def thin_box(width: int = 16) -> RenderScene:
    """A 200 mm box of homogeneous medium, optical depth 0.55 across (HG g = 0.9, albedo 0.91), lit by a
    point light 30 mm above it and seen from the side (``width`` x ``width`` pixels): multiple scattering
    in a thin medium near a small light (not in :data:`SCENES`)."""
    return RenderScene(
        Medium(0.00025, 0.0025, HenyeyGreenstein(0.9)), (0.0, 0.0, 0.0), (200.0, 200.0, 200.0),
        lights=(PointLight((100.0, 120.0, 230.0), 1e3),),
        camera=Camera((100.0, -260.0, 110.0), (100.0, 100.0, 110.0), fov=50.0, width=width, height=width),
        name="thin",
    )  # fmt: skip


SCENES: dict[str, Callable[..., RenderScene]] = {
    "room": room,
    "haze": haze,
    "spot": spot,
    "cloud": cloud,
    "plume": plume,
    "enclosure": enclosure,
}


def build_scene(name: str, width: int = 64, height: int = 64, resolution: int = 32) -> RenderScene:
    """The scene called ``name`` (one of :data:`SCENES`) at ``width`` x ``height`` pixels."""
    if name not in SCENES:
        raise ValueError(f"scene = {name!r} is unknown; valid: {', '.join(SCENES)}")
    return SCENES[name](width, height, resolution)
