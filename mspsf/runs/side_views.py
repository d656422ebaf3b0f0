"""The paper's Fig. 1 analog: side views of the laser in the tank at rising b, with a volpath spot check.

The custom engine's ``side_view`` tally (radiance at +y per unit power); the spot check compares Mitsuba's
``volpath`` with it on the strip's total (:func:`spot_check_row`; why: docs/validation.md).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from mspsf import __version__
from mspsf.mc.mitsuba_fig1 import FIG1_B
from mspsf.runs.engine_crosscheck import totals_agreement_row
from mspsf.runs.mc_batches import RunSpec
from mspsf.scene import Beam, HenyeyGreenstein, Medium, Tank
from mspsf.store import Store, content_key

SIDE_VIEW_SIZE = 200.0  # mm, width and height of the Fig. 1 tank (the images stay small)
BEAM_RADIUS = 1.0  # mm, the Fig. 1 beam
VOLPATH_B = FIG1_B[1]
VOLPATH_BEAM_RADIUS = 5.0  # mm; volpath needs a beam of finite width (a plate with a hole)
VOLPATH_RENDERS = 16
"""Independent volpath renders of ``config.volpath_spp`` each, the source of the totals' spread."""
VOLPATH_PIXEL = 4.0  # mm: larger pixels than the figure's, since both estimators are noisy here
CROP_COLUMNS = 10  # the first 40 mm along the beam
CROP_ROWS = 3  # |z| <= 6 mm
TRACER_PHOTON_FACTOR = 10  # the tracer's spot-check run has 10x the side-view photons (it is cheap)


def _grid(pixel: float = 2.0) -> Any:
    from mspsf.mc import TallyGrid

    return TallyGrid(view_dx=pixel, view_dz=pixel)


def side_view_tank(config: Any, b: float, beam_radius: float = BEAM_RADIUS) -> Tank:
    """The Fig. 1 tank (184 x 200 x 200 mm by default) with the medium of ``config`` and scattering b."""
    return Tank(
        Medium(config.absorption, b, HenyeyGreenstein(config.g)),
        length=config.length,
        width=SIDE_VIEW_SIZE,
        height=SIDE_VIEW_SIZE,
        beam=Beam(beam_radius),
    )


def side_view_specs(config: Any) -> dict[tuple[str, float, Any], RunSpec]:
    """One side-view run per b of :data:`mspsf.mc.mitsuba_fig1.FIG1_B`, and the wide-beam spot-check run."""
    specs = {
        ("side_view", b, BEAM_RADIUS): RunSpec(
            side_view_tank(config, b),
            config.side_view_photons,
            config.batches,
            config.seed + 4,
            ("side_view",),
            None,
            _grid(),
        )
        for b in FIG1_B
    }
    specs[("side_view", VOLPATH_B, VOLPATH_BEAM_RADIUS)] = RunSpec(
        side_view_tank(config, VOLPATH_B, VOLPATH_BEAM_RADIUS),
        config.side_view_photons * TRACER_PHOTON_FACTOR,
        config.batches,
        config.seed + 5,
        ("side_view",),
        None,
        _grid(VOLPATH_PIXEL),
    )
    return specs


def spot_check_crop(config: Any) -> tuple[int, int, int, int]:
    """The spot check's window ``(ix0, iz0, nx, nz)`` in side-view pixels: the first 40 mm, |z| <= 6 mm."""
    tank = side_view_tank(config, VOLPATH_B, VOLPATH_BEAM_RADIUS)
    iz0 = _grid(VOLPATH_PIXEL).resolve(tank).nvz // 2 - CROP_ROWS // 2
    return (0, iz0, CROP_COLUMNS, CROP_ROWS)


def _volpath_render(config: Any, seed: int, backend: str | None) -> np.ndarray:
    from mspsf.mc.mitsuba_volpath import volpath_side_view

    return volpath_side_view(
        side_view_tank(config, VOLPATH_B, VOLPATH_BEAM_RADIUS),
        config.volpath_spp,
        seed,
        grid=_grid(VOLPATH_PIXEL),
        crop=spot_check_crop(config),
        backend=backend or "llvm",
    )


def _volpath_key(config: Any, seed: int) -> str:
    """Content key of one spot-check render: tank, spp, seed, grid, crop, Mitsuba and mspsf versions."""
    import mitsuba

    return content_key(
        {
            "tank": side_view_tank(config, VOLPATH_B, VOLPATH_BEAM_RADIUS).to_dict(),
            "spp": config.volpath_spp,
            "seed": seed,
            "pixel": VOLPATH_PIXEL,
            "crop": spot_check_crop(config),
            "renderer": ["volpath", mitsuba.__version__, __version__],
        }
    )


def _volpath_seeds(config: Any) -> list[int]:
    return [(VOLPATH_RENDERS * config.seed + i) % 2**32 for i in range(VOLPATH_RENDERS)]


def uncached_volpath_renders(config: Any, store: Store) -> int:
    """How many of the spot check's renders ``store`` does not hold yet."""
    return sum(
        not store.path("volpath", _volpath_key(config, seed)).exists() for seed in _volpath_seeds(config)
    )


def volpath_spot_renders(
    config: Any,
    backend: str | None,
    on_render: Callable[[], Any] | None = None,
    store: Store | None = None,
) -> np.ndarray:
    """:data:`VOLPATH_RENDERS` volpath renders of the spot-check window (renders, strip_z, strip_x),
    1/(mm^2 sr) per unit power, seeds ``VOLPATH_RENDERS * config.seed + i`` mod 2^32, cached in ``store``."""
    images = []
    for seed in _volpath_seeds(config):
        if store is None:
            images.append(_volpath_render(config, seed, backend))
        else:
            stored, _ = store.obtain(
                "volpath",
                _volpath_key(config, seed),
                lambda seed=seed: xr.Dataset({"image": (("z", "x"), _volpath_render(config, seed, backend))}),
            )
            images.append(stored["image"].values)
        if on_render is not None:
            on_render()
    return np.array(images)


def tracer_spot_strip(config: Any, side_view: np.ndarray) -> np.ndarray:
    """The spot-check window of the tracer's per-batch side views (batch, view_z, view_x)."""
    _, iz0, nx, nz = spot_check_crop(config)
    return side_view[:, iz0 : iz0 + nz, :nx]


def spot_check_row(config: Any, renders: np.ndarray, tracer_strip: np.ndarray) -> dict:
    """The report row of the spot check: the strip's total, volpath renders against tracer batches."""
    return totals_agreement_row(
        VOLPATH_B,
        f"side view, first 40 mm, {VOLPATH_BEAM_RADIUS:g} mm beam, whole strip: volpath vs custom tracer",
        renders.reshape(len(renders), -1),
        tracer_strip.reshape(len(tracer_strip), -1),
        note=f"{len(renders)} volpath renders x {config.volpath_spp} spp, {len(tracer_strip)} tracer batches",
    )


def side_view_analysis(
    config: Any,
    runs: dict,
    backend: str | None,
    on_render: Callable[[], Any] | None = None,
    store: Store | None = None,
) -> tuple[xr.Dataset, dict[str, Any]]:
    """The side views (fig1_b, view_z, view_x) with their batches, the volpath and tracer strips with
    their renders / batches, the totals' ratio (95 %) and the agreement row; ``on_render()`` per render."""
    batches = xr.concat([runs[("side_view", b, BEAM_RADIUS)]["side_view"] for b in FIG1_B], dim="fig1_b")
    batches = batches.assign_coords(fig1_b=list(FIG1_B))
    views = batches.mean("batch", keep_attrs=True)
    tracer = runs[("side_view", VOLPATH_B, VOLPATH_BEAM_RADIUS)]["side_view"].values
    strip_tracer = tracer_spot_strip(config, tracer)
    renders = volpath_spot_renders(config, backend, on_render, store)
    row = spot_check_row(config, renders, strip_tracer)
    strip = ("strip_z", "strip_x")
    data = xr.Dataset(
        coords={"strip_x": VOLPATH_PIXEL * (np.arange(CROP_COLUMNS) + 0.5)},
        data_vars={
            "fig1_side_view": views.rename("fig1_side_view"),
            "fig1_side_view_batches": batches.astype(np.float32).rename({"batch": "view_batch"}),
            "volpath_strip": (strip, renders.mean(axis=0)),
            "volpath_strip_renders": (("volpath_render", *strip), renders),
            "tracer_strip": (strip, strip_tracer.mean(axis=0)),
            "tracer_strip_batches": (("tracer_batch", *strip), strip_tracer),
            **{
                f"volpath_total_ratio{end}": row.get(f"ratio{key}", np.nan)
                for end, key in (("", ""), ("_low", " low"), ("_high", " high"))
            },
        },
    )
    return data, row
