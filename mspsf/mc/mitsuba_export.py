"""The tank as a Mitsuba 3 XML scene that the ``mitsuba`` command renders: the volpath side view.

The scene is :func:`mspsf.mc.mitsuba_volpath.volpath_side_view_scene` over the whole side view: the
tank (a ``cube`` with a ``null`` BSDF around its medium), the beam as a ``directional`` emitter behind
a black plate with a hole of the beam's radius (unit power), an orthographic camera at +y looking
along -y and Mitsuba's stock ``volpath`` integrator (which supports media; ``ptracer`` does not).
Pixels are square, ``length / resolution`` mm, so the image is pixel for pixel the ``side_view``
tally of the light tracers on :func:`export_grid`: the radiance per unit launched power, 1/(mm^2 sr).
A pencil beam cannot be rendered this way (camera rays never meet a delta beam): the beam must have a
radius > 0.

Beside ``NAME.xml`` go ``NAME_plate.ply`` (the plate) and, for a heterogeneous tank,
``NAME_density.vol`` (Mitsuba's binary grid), both referenced by relative file names. Mitsuba's XML
writer decomposes every transform into scale, rotate and translate and gets that wrong (the default
tank came out as x -0.47..184.47 mm, |y|, |z| <= 520.9 mm), so each ``to_world`` is written as its
exact matrix. The sampler's seed is the XML default ``seed``: ``mitsuba -D seed=3 NAME.xml`` renders
an independent image. Lengths in mm.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from mspsf.mc.mitsuba_ref import _set_variant
from mspsf.mc.mitsuba_volpath import volpath_side_view_scene
from mspsf.mc.tallies import TallyGrid
from mspsf.scene import Tank

__all__ = ["export_grid", "write_scene_xml"]

TRANSFORMED = {"tank": "shape", "camera": "sensor"}
"""The scene entries with a ``to_world`` (name -> XML tag)."""


def export_grid(tank: Tank, resolution: int) -> TallyGrid:
    """The side-view pixels of an exported scene: ``resolution`` columns along the tank, square pixels."""
    pixel = tank.length / resolution
    return TallyGrid(view_dx=pixel, view_dz=min(pixel, tank.height))


def _matrix_text(transform: Any) -> str:
    return " ".join(repr(float(v)) for v in np.array(transform.matrix, dtype=np.float64).ravel())


def _exact_transforms(text: str, scene: dict[str, Any]) -> str:
    """``text`` with the ``to_world`` of every entry of :data:`TRANSFORMED` replaced by its exact matrix."""
    for name, tag in TRANSFORMED.items():
        matrix = _matrix_text(scene[name]["to_world"])
        text, count = re.subn(
            rf'(<{tag} type="[^"]+" name="{name}">.*?<transform name="to_world">).*?(</transform>)',
            lambda m, matrix=matrix: (
                f'{m.group(1)}\n            <matrix value="{matrix}"/>\n        {m.group(2)}'
            ),
            text,
            count=1,
            flags=re.S,
        )
        if count != 1:  # pragma: no cover - a change in Mitsuba's writer
            raise RuntimeError(f"could not find the to_world transform of {name!r} in the written XML")
    return text


def _seed_default(text: str) -> str:
    """The sampler's seed as the XML default ``seed`` (0), settable with ``mitsuba -D seed=N``."""
    text, count = re.subn(r'<integer name="seed" value="0"/>', '<integer name="seed" value="$seed"/>', text)
    if count != 1:  # pragma: no cover - a change in Mitsuba's writer
        raise RuntimeError("could not find the sampler's seed in the written XML")
    return re.sub(r'(<scene version="[^"]*">\n)', r'\1    <default name="seed" value="0"/>\n', text, count=1)


def write_scene_xml(tank: Tank, path: str | os.PathLike, *, resolution: int = 256, spp: int = 64) -> Path:
    """Write the tank's volpath side view as a Mitsuba 3 XML scene (``mitsuba path`` renders it); return
    the path. ``resolution``: pixels along the tank; ``spp``: samples per pixel. Uses the
    ``llvm_ad_mono`` variant unless one is already set."""
    import mitsuba as mi

    if mi.variant() is None:
        _set_variant("llvm")
    path = Path(path)
    volume = None
    if tank.density is not None:
        vol_path = path.with_name(path.stem + "_density.vol")
        data = np.ascontiguousarray(np.transpose(tank.density.values, (2, 1, 0))[..., None], dtype=np.float32)
        mi.VolumeGrid(data).write(str(vol_path))
        volume = {"filename": vol_path.name}
    scene = volpath_side_view_scene(tank, grid=export_grid(tank, resolution), spp=spp, volume=volume)
    plate_path = path.with_name(path.stem + "_plate.ply")
    scene["plate"].write_ply(str(plate_path))
    scene["plate"] = {
        "type": "ply",
        "filename": plate_path.name,
        "bsdf": {"type": "diffuse", "reflectance": {"type": "uniform", "value": 0.0}},
    }
    scene["camera"]["sampler"]["seed"] = 0
    state = mi.parser.parse_dict(mi.parser.ParserConfig(mi.variant()), scene)
    mi.parser.write_file(state, str(path))
    path.write_text(_seed_default(_exact_transforms(path.read_text(), scene)))
    return path
