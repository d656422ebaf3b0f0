"""The volpath spot check of the validation report, repeated over independent seeds (slow).

Each repeat is the report's comparison (:func:`mspsf.runs.side_views.spot_check_row`: the strip's
total, 16 volpath renders against 8 tracer batches, Welch's test at 99.9 %) at a small volpath budget
(2048 spp per render instead of the default 16384) with its own seeds for both estimators. If the
comparison is honest its z scores over the repeats are standard normal: their mean within
``norm.isf(0.0005) / sqrt(R)`` of 0 and their mean square inside the 99.9 % interval of chi^2_R / R.
The same renders against the tracer in a medium with 10x the absorption (a = 0.003 /mm; the strip's
total drops by about 30 %) must move the mean z beyond that bound. Lengths in mm, coefficients in 1/mm.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

from mspsf.mc import simulate
from mspsf.runs import side_views as sv
from mspsf.runs.validation import ValidationConfig
from mspsf.scene import Beam, HenyeyGreenstein, Medium, Tank

REPEATS = 16
SPP = 2048


def _tracer(config: ValidationConfig, absorption: float, seed0: int) -> np.ndarray:
    tank = Tank(
        Medium(absorption, sv.VOLPATH_B, HenyeyGreenstein(config.g)),
        length=config.length,
        width=sv.SIDE_VIEW_SIZE,
        height=sv.SIDE_VIEW_SIZE,
        beam=Beam(sv.VOLPATH_BEAM_RADIUS),
    )
    photons = config.side_view_photons * sv.TRACER_PHOTON_FACTOR // config.batches
    views = [
        simulate(
            tank, photons, seed0 + i, tallies=["side_view"], grid=sv._grid(sv.VOLPATH_PIXEL), progress=False
        ).side_view
        for i in range(config.batches)
    ]
    return sv.tracer_spot_strip(config, np.array(views))


@pytest.mark.slow
def test_spot_check_is_calibrated_over_seeds_and_sees_a_wrong_medium():
    base = dataclasses.replace(ValidationConfig(), volpath_spp=SPP)
    right, wrong = [], []
    for r in range(REPEATS):
        config = dataclasses.replace(base, seed=500 + r)
        renders = sv.volpath_spot_renders(config, None)
        right.append(sv.spot_check_row(config, renders, _tracer(config, config.absorption, 10_000 + 100 * r)))
        wrong.append(
            sv.spot_check_row(config, renders, _tracer(config, 10 * config.absorption, 20_000 + 100 * r))
        )
    z, z_wrong = (np.array([row["z"] for row in rows]) for rows in (right, wrong))
    mean_bound = stats.norm.isf(0.0005) / math.sqrt(REPEATS)
    square_range = stats.chi2.ppf(0.0005, REPEATS) / REPEATS, stats.chi2.isf(0.0005, REPEATS) / REPEATS
    print(
        f"ratio {np.mean([w['ratio'] for w in right]):.3f}, mean z {z.mean():.2f}, "
        f"mean z^2 {np.mean(z**2):.2f}, false alarms {sum(not w['agree'] for w in right)}/{REPEATS}; "
        "wrong medium: ratio "
        f"{np.mean([w['ratio'] for w in wrong]):.3f}, mean z {z_wrong.mean():.2f}, "
        f"found {sum(not w['agree'] for w in wrong)}/{REPEATS}"
    )
    assert abs(z.mean()) < mean_bound
    assert square_range[0] < np.mean(z**2) < square_range[1]
    assert z_wrong.mean() > mean_bound
