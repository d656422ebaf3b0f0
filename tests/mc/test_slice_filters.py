"""The ``slice_filters`` tally: the paper's estimator for several direction filters from one run's photons.

Each filter's image must be the ``slice`` tally of a run with that filter and the same seed, bit for
bit (same photons, same fixed-point sums): the independent source is the engine's own single-filter
path, which the engine cross-check and the validation already test against Mitsuba.
"""

from __future__ import annotations

import numpy as np
import pytest

from mspsf.mc import TankResult, simulate
from mspsf.mc.tallies import NO_FILTER
from mspsf.scene import HenyeyGreenstein, Medium, Tank

TANK = Tank(Medium(0.0003, 0.2, HenyeyGreenstein(0.9)), length=60.0, width=40.0, height=40.0)
ANGLES = (2.0, 10.0, None)


@pytest.fixture(scope="module")
def filtered() -> TankResult:
    return simulate(TANK, 20_000, 7, tallies=["slice", "slice_filters"], filter_angles=ANGLES, progress=False)


@pytest.mark.parametrize("angles", [ANGLES, (10.0, 2.0), (None, 5.0), (30.0,)])
def test_each_filter_is_the_slice_of_a_run_with_that_filter(angles):
    """Any order of the filters, with or without the unfiltered one (the engine scores each event once,
    in the class of the narrowest filter it passes, and sums the classes on the host)."""
    run = simulate(TANK, 20_000, 7, tallies=["slice_filters"], filter_angles=angles, progress=False)
    for index, angle in enumerate(angles):
        alone = simulate(TANK, 20_000, 7, tallies=["slice"], max_angle=angle, progress=False)
        assert alone.slice.sum() > 0
        np.testing.assert_array_equal(run.slice_filters[index], alone.slice)


def test_wider_filters_keep_more_events_and_the_main_filter_is_unchanged(filtered):
    narrow, wide, every = filtered.slice_filters
    assert np.all(narrow <= wide) and np.all(wide <= every)
    assert narrow.sum() < wide.sum() < every.sum()
    default = simulate(TANK, 20_000, 7, tallies=["slice"], progress=False)  # max_angle 5 degrees
    np.testing.assert_array_equal(filtered.slice, default.slice)


def test_dataset_labels_the_filters_and_reads_back(filtered):
    ds = filtered.to_dataset()
    assert ds["slice_filters"].dims == ("filter", "z", "x")
    np.testing.assert_array_equal(ds["filter"].values, [2.0, 10.0, NO_FILTER])
    back = TankResult.from_dataset(ds)
    assert back.filter_angles == ANGLES
    np.testing.assert_array_equal(back.slice_filters, filtered.slice_filters)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(tallies=["slice"], filter_angles=(2.0,)), "need that tally"),
        (dict(tallies=["slice_filters"]), "needs at least one filter angle"),
        (dict(tallies=["slice_filters"], filter_angles="10"), "not a collection"),
        (dict(tallies=["slice_filters"], filter_angles=(0.0,)), "filter_angles entry = 0.0"),
        (dict(tallies=["slice_filters"], filter_angles=(2.0, 2.0)), "repeats"),
        (dict(tallies=["slice_filters"], filter_angles=(2.0,), engine="mitsuba"), "not implemented"),
    ],
)
def test_bad_filter_arguments_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        simulate(TANK, 100, 1, progress=False, **kwargs)
