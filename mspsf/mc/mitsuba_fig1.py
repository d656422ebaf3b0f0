"""Fig. 1 analog of the paper: side views of the laser in the tank at rising scattering coefficient b.

The paper's Fig. 1 photographs a laser beam crossing a tank of water as the concentration of the
scattering additive rises: a thin line at low b that blurs into a glow as multiple scattering takes
over. :func:`side_views_at_rising_b` computes the same sequence as the ``side_view`` tally (radiance
seen from +y, per unit launched power) with either Monte Carlo reference, stacked along a ``b``
dimension, so a figure can be drawn from the stored dataset. Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mspsf.mc.tallies import TallyGrid
from mspsf.scene import Beam, HenyeyGreenstein, Medium, Tank

__all__ = ["FIG1_B", "side_views_at_rising_b"]

FIG1_B = (0.01, 0.05, 0.1, 0.2, 0.4611)
"""Default scattering coefficients (1/mm): from a nearly clear tank to the paper's densest medium."""


def side_views_at_rising_b(
    b_values: Sequence[float] = FIG1_B,
    photons: int = 200_000,
    seed: int = 0,
    *,
    engine: str = "mitsuba",
    absorption: float = 0.0003,
    g: float = 0.9,
    length: float = 184.0,
    width: float = 200.0,
    height: float = 200.0,
    beam_radius: float = 1.0,
    grid: TallyGrid | None = None,
    backend: str | None = None,
    progress: bool = False,
):
    """Side views (radiance per unit launched power, 1/(mm^2 sr)) for each b, as an xarray.Dataset.

    Parameters
    ----------
    b_values : sequence of float
        Scattering coefficients in 1/mm (default :data:`FIG1_B`).
    photons, seed : int
        Photons per tank; tank ``i`` uses seed ``seed + i``.
    engine : {"mitsuba", "custom"}
        Which Monte Carlo reference (see :func:`mspsf.mc.simulate`).
    absorption, g : float
        Absorption (1/mm) and Henyey-Greenstein g of the medium (the paper's 0.0003 /mm and 0.9).
    length, width, height, beam_radius : float
        Tank and beam in mm (the paper's 184 mm length; a 200 mm cross-section keeps the image small).
    grid : TallyGrid, optional
        Side-view pixels (default 2 x 2 mm).

    Returns
    -------
    xarray.Dataset with ``side_view`` (b, view_z, view_x) and ``events_per_photon`` (b); coordinates in
    mm and 1/mm, the engine and tank settings in the attributes.
    """
    import xarray as xr

    from mspsf.mc import simulate

    grid = TallyGrid(view_dx=2.0, view_dz=2.0) if grid is None else grid
    views, events, result = [], [], None
    for i, b in enumerate(b_values):
        tank = Tank(
            Medium(absorption, float(b), HenyeyGreenstein(g)),
            length=length,
            width=width,
            height=height,
            beam=Beam(beam_radius),
        )
        result = simulate(
            tank,
            photons,
            seed + i,
            tallies=["side_view"],
            grid=grid,
            backend=backend,
            progress=progress,
            engine=engine,
        )
        views.append(result.side_view)
        events.append(result.events_per_photon)
    if result is None:
        raise ValueError("b_values is empty; give at least one scattering coefficient (1/mm)")
    g_res = result.grid
    return xr.Dataset(
        {
            "side_view": (
                ("b", "view_z", "view_x"),
                np.array(views),
                {"units": "1/(mm^2 sr)", "long_name": "side-view radiance per unit launched power"},
            ),
            "events_per_photon": (("b",), np.array(events), {"units": "1"}),
        },
        coords={
            "b": ("b", np.asarray(b_values, dtype=np.float64), {"units": "1/mm", "long_name": "scattering"}),
            "view_x": ("view_x", g_res.view_x, {"units": "mm"}),
            "view_z": ("view_z", g_res.view_z, {"units": "mm"}),
        },
        attrs={
            "title": "Fig. 1 analog: side views of the laser at rising b",
            "engine": engine,
            "backend": result.backend,
            "photons": int(photons),
            "seed": int(seed),
            "absorption_per_mm": float(absorption),
            "g": float(g),
            "length_mm": float(length),
            "width_mm": float(width),
            "height_mm": float(height),
            "beam_radius_mm": float(beam_radius),
        },
    )
