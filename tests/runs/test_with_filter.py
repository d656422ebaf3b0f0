"""The validation's other direction filters come from the main run's slice_filters tally."""

from __future__ import annotations

import math

import numpy as np

from mspsf.mc import TallyGrid, simulate
from mspsf.runs.mc_batches import RunSpec
from mspsf.runs.validation import ValidationConfig, main_run_spec, with_filter
from mspsf.scene import HenyeyGreenstein, Medium, Tank

TANK = Tank(Medium(0.0003, 0.2, HenyeyGreenstein(0.9)), length=60.0, width=40.0, height=40.0)


def test_with_filter_is_the_run_of_that_filter():
    main = simulate(
        TANK, 20_000, 3, tallies=["slice", "slice_filters"], filter_angles=(2.0, 10.0, None), progress=False
    ).to_dataset()
    for angle in (2.0, 10.0, None):
        alone = simulate(TANK, 20_000, 3, tallies=["slice"], max_angle=angle, progress=False).to_dataset()
        filtered = with_filter(main, angle)
        np.testing.assert_array_equal(filtered["slice"].values, alone["slice"].values)
        assert filtered.attrs["max_angle_deg"] == alone.attrs["max_angle_deg"] or (
            angle is None and math.isnan(filtered.attrs["max_angle_deg"])
        )
    assert main.attrs["max_angle_deg"] == 5.0  # the main run is left as it was


def test_the_main_run_records_the_configs_filters():
    spec = main_run_spec(ValidationConfig(max_angle_sweep=(3.0, None)), 0.2)
    assert "slice_filters" in spec.tallies and spec.filter_angles == (3.0, None)
    none = main_run_spec(ValidationConfig(max_angle_sweep=()), 0.2)
    assert "slice_filters" not in none.tallies and none.filter_angles == ()


def test_run_keys_tell_the_filters_apart():
    def spec(angles):
        tallies = ("slice", "slice_filters") if angles else ("slice",)
        return RunSpec(TANK, 100, 2, 1, tallies, 5.0, TallyGrid(), filter_angles=angles)

    keys = {spec(angles).batch_key(0) for angles in [(), (2.0,), (10.0,), (2.0, None)]}
    assert len(keys) == 4
