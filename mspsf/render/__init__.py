"""The paper's fast renderer (Algorithms 1 and 2), single scattering, and Mitsuba volpath references.

Lengths in mm, coefficients in 1/mm. Import :mod:`mspsf` first (it points Dr.Jit at libLLVM >= 16).

- :mod:`~mspsf.render.scene`: :class:`RenderScene` (a medium over a box, homogeneous or with a
  :class:`mspsf.scene.DensityGrid`), :class:`PointLight`, :class:`SpotLight`,
  :class:`DirectionalLight`, :class:`Camera` (perspective), :class:`Occluder` (opaque, black).
- :mod:`~mspsf.render.renderer`: :func:`render` / :class:`Renderer` with :class:`RenderSettings`:
  Algorithm 1 per light (column density / ``ell_2`` volume, the unscattered and scattered light
  volumes, Gaussian pyramids of :mod:`~mspsf.render.pyramid`), then the passes per light; the ray
  marchers (single scattering, Algorithm 2) in :mod:`~mspsf.render.marching`, the readings of the
  multiple-scattering contribution (:class:`~mspsf.render.weights.MSWeight`) in
  :mod:`~mspsf.render.weights`, Dr.Jit helpers in :mod:`~mspsf.render.kernels`, model tables (eq. 18,
  P_MS, ``<theta^2>`` from :mod:`mspsf.model`, the Poisson-HG angular table) in :mod:`~mspsf.render.tables`.
- :mod:`~mspsf.render.scenes`: the six procedural scenes (room, haze, spot, cloud, plume, enclosure).
- :mod:`~mspsf.render.mitsuba_ref`: the same scenes for Mitsuba 3 and cached volpath references.
- :mod:`~mspsf.render.side_by_side`, :mod:`~mspsf.render.compare`: images side by side and metrics.
- :mod:`~mspsf.render.cli_job`: ``mspsf render SCENE``.

>>> import mspsf
>>> from mspsf.render import build_scene, render, RenderSettings
>>> result = render(build_scene("spot", 16, 16, 8), RenderSettings(resolution=16, spp=1))
>>> result.total.shape
(16, 16)
"""

from mspsf.render.renderer import Renderer, RenderResult, RenderSettings, render
from mspsf.render.scene import Camera, DirectionalLight, Occluder, PointLight, RenderScene, SpotLight
from mspsf.render.scenes import SCENES, build_scene

__all__ = [
    "SCENES",
    "Camera",
    "DirectionalLight",
    "Occluder",
    "PointLight",
    "RenderResult",
    "RenderScene",
    "RenderSettings",
    "Renderer",
    "SpotLight",
    "build_scene",
    "render",
]
