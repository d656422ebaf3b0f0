"""The Fig. 1 analog: side views at rising b from the Mitsuba light tracer. Lengths in mm.

Structural checks only (no statistics): the side views' physics is tested against the custom engine
and against volpath in ``test_mitsuba_agreement.py``, ``test_mitsuba_slow.py`` and
``test_mitsuba_volpath.py``.
"""

from __future__ import annotations

import numpy as np

import mspsf  # noqa: F401
from mspsf.mc import TallyGrid, simulate
from mspsf.mc.mitsuba_fig1 import side_views_at_rising_b
from mspsf.scene import Beam, HenyeyGreenstein, Medium, Tank


def test_side_views_at_rising_b_is_a_stack_of_side_view_tallies():
    """Each slice of the dataset is exactly the side_view tally of the corresponding tank and seed;
    the events per photon rise with b (deterministic for these seeds: b L = 0.09 .. 0.37)."""
    bs = [0.005, 0.01, 0.02]
    ds = side_views_at_rising_b(bs, photons=5000, seed=3, length=18.4, width=40.0, height=40.0)
    assert ds["side_view"].dims == ("b", "view_z", "view_x")
    assert ds.sizes["b"] == 3 and ds.attrs["engine"] == "mitsuba"
    assert ds["side_view"].attrs["units"] == "1/(mm^2 sr)"
    tank = Tank(
        Medium(0.0003, 0.01, HenyeyGreenstein(0.9)), length=18.4, width=40.0, height=40.0, beam=Beam(1.0)
    )
    r = simulate(
        tank,
        5000,
        seed=4,
        tallies=["side_view"],
        grid=TallyGrid(view_dx=2.0, view_dz=2.0),
        progress=False,
        engine="mitsuba",
    )
    np.testing.assert_array_equal(ds["side_view"].sel(b=0.01).values, r.side_view)
    assert np.all(np.diff(ds["events_per_photon"].values) > 0)
