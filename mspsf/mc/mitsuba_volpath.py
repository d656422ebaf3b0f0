"""Spot check of the side view with Mitsuba's stock ``volpath`` integrator (a camera-side estimator).

The light tracers score the side view by next-event estimation from every scattering event towards
+y. ``volpath`` computes the same radiance from the other end: camera rays from an orthographic
camera at +y looking along -y through the tank, emitter sampling at every vertex. A collimated beam
cannot be reached by camera rays, so it is built as a ``directional`` emitter (direction +x) behind
an absorbing plate at x = -EMITTER_GAP with a circular hole of the beam's radius (a polygon of
``segments`` sides with the disk's area), irradiance ``1 / (pi R^2)`` so the beam carries unit power:
the image is then the side-view radiance per unit launched power, in 1/(mm^2 sr), pixel for pixel
the ``side_view`` tally of :class:`mspsf.mc.TankResult` (box pixel filter, the tally's pixel grid; a
crop window renders only part of it). A pencil beam cannot be rendered this way: the beam must be
wide (radius > 0). Lengths in mm.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mspsf.mc.mitsuba_ref import EMITTER_GAP, _set_variant, tank_shape_dict
from mspsf.mc.tallies import TallyGrid
from mspsf.scene import Tank

__all__ = ["volpath_side_view", "volpath_side_view_scene"]


def _plate(mi, tank: Tank, segments: int):
    """A black annulus at x = -EMITTER_GAP: inner polygon with the beam disk's area, outer radius
    beyond the tank's cross-section."""
    r = tank.beam.radius
    inner = r * math.sqrt(2 * math.pi / (segments * math.sin(2 * math.pi / segments)))  # equal area
    outer = 2.0 * max(tank.width, tank.height)
    phi = np.arange(segments) * (2 * math.pi / segments)
    ring = [
        np.stack([np.full(segments, -EMITTER_GAP), rad * np.cos(phi), rad * np.sin(phi)], 1)
        for rad in (inner, outer)
    ]
    vertices = np.concatenate(ring).astype(np.float32)
    i = np.arange(segments)
    j = (i + 1) % segments
    faces = np.concatenate([np.stack([i, j, segments + i], 1), np.stack([j, segments + j, segments + i], 1)])
    mesh = mi.Mesh(
        "plate",
        vertex_count=2 * segments,
        face_count=2 * segments,
        props=mi.Properties(),
        has_vertex_normals=False,
        has_vertex_texcoords=False,
    )
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(vertices.ravel())
    params["faces"] = mi.UInt32(faces.astype(np.uint32).ravel())
    params.update()
    return mesh


def volpath_side_view_scene(
    tank: Tank,
    *,
    grid: TallyGrid | None = None,
    crop: tuple[int, int, int, int] | None = None,
    spp: int = 256,
    segments: int = 256,
    max_depth: int = -1,
    volume: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The scene dictionary of the volpath side view (a Mitsuba variant must be set).

    ``crop`` = ``(ix0, iz0, nx, nz)`` in side-view pixels (columns along x from x = 0, rows along z
    from the bottom), as in :attr:`mspsf.mc.TankResult.side_view`; None renders the whole view.
    ``volume`` replaces the in-memory density grid (e.g. ``{"filename": ...}`` for an XML export).
    """
    import mitsuba as mi

    if tank.beam.radius <= 0:
        raise ValueError(
            f"beam radius = {tank.beam.radius!r} mm is not valid for the volpath side view; valid: > 0 mm "
            "(a pencil beam cannot pass a hole in a plate)"
        )
    g = (TallyGrid() if grid is None else grid).resolve(tank)
    T = mi.ScalarTransform4f
    aspect_scale = g.view_dz / g.view_dx
    film: dict[str, Any] = {
        "type": "hdrfilm",
        "width": g.nvx,
        "height": g.nvz,
        "pixel_format": "luminance",
        "rfilter": {"type": "box"},
    }
    if crop is not None:
        ix0, iz0, nx, nz = (int(v) for v in crop)
        if not (0 <= ix0 and 0 <= iz0 and nx > 0 and nz > 0 and ix0 + nx <= g.nvx and iz0 + nz <= g.nvz):
            raise ValueError(f"crop = {crop!r} is not valid; valid: inside the {g.nvx} x {g.nvz} side view")
        film.update(crop_offset_x=ix0, crop_offset_y=iz0, crop_width=nx, crop_height=nz)
    return {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": int(max_depth)},
        "tank": tank_shape_dict(tank, volume),
        "plate": _plate(mi, tank, segments),
        "sun": {
            "type": "directional",
            "direction": [1.0, 0.0, 0.0],
            "irradiance": {"type": "uniform", "value": 1.0 / (math.pi * tank.beam.radius**2)},
        },
        # up = -z: film columns run along +x from x = 0 and rows along +z from the bottom.
        "camera": {
            "type": "orthographic",
            "to_world": T()
            .look_at(
                origin=[tank.length / 2, tank.width / 2 + 1.0, 0.0],
                target=[tank.length / 2, 0.0, 0.0],
                up=[0.0, 0.0, -1.0],
            )
            .scale([tank.length / 2, tank.length / 2 * aspect_scale, 1.0]),
            "near_clip": 0.5,
            "far_clip": tank.width + 10.0,
            "film": film,
            "sampler": {"type": "independent", "sample_count": int(spp)},
        },
    }


def volpath_side_view(
    tank: Tank,
    spp: int,
    seed: int,
    *,
    grid: TallyGrid | None = None,
    crop: tuple[int, int, int, int] | None = None,
    backend: str = "llvm",
    segments: int = 256,
    max_depth: int = -1,
) -> np.ndarray:
    """Render the side view with ``volpath``: radiance per unit launched power, 1/(mm^2 sr), shape
    (view_z, view_x) of the (cropped) tally grid; ``seed`` selects independent renders.
    ``max_depth`` is volpath's (-1: every order; 2: single scattering only)."""
    mi = _set_variant(backend)
    scene = mi.load_dict(
        volpath_side_view_scene(tank, grid=grid, crop=crop, spp=spp, segments=segments, max_depth=max_depth)
    )
    image = mi.render(scene, spp=int(spp), seed=int(seed))
    return np.array(image, dtype=np.float64)[..., 0]
