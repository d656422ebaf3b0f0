"""The noise-corrected RMSE's standard error (:func:`mspsf.render.compare.rmse_standard_error`)
against the spread of the corrected RMSE itself over simulated references.

A fixed image differs from a true one by ``d`` per pixel (sign random); each trial draws a reference
from ``batches`` Gaussian batches, scores the image with :func:`~mspsf.render.compare.image_metrics`
and computes the formula. The formula's median over the trials must match the RMSE's spread over them
within ``TOLERANCE``: measured on the five seed sets of ``SEEDS`` the ratio was 0.975-1.011
(haze-like, ``d = 2 e``, 16 batches), 0.966-1.013 (``d = e``, 3 batches) and 0.966-0.989 (``d = e``,
2 batches). Each of three plausible mistakes fails at least one case on every seed set (measured):
``(x - r)^2`` and ``stderr^4`` taken for ``d^2`` and ``e^4`` (1.09-1.12 / 1.37-1.44 / 1.52-1.56), the
noise estimate's own variance left out (0.84-0.85 at 2 batches), the cross term ``4 d^2 e^2`` left
out (0.34 / 0.63-0.66 / 0.68-0.70).
"""

import numpy as np
import pytest

from mspsf.render.compare import image_metrics, rmse_standard_error

SEEDS = (1829081691, 980261637, 548288230, 426347680, 766609742)
"""Drawn at random (``secrets.randbelow(2**31)``), nobody's choice."""

CASES = ((2.0, 16), (1.0, 3), (1.0, 2))
"""(d / e, batches): the haze at 256x256 (error about twice the noise, 16 batches) and two cases where
the noise estimate's own error matters."""

TOLERANCE = 0.08
"""Five standard errors of the ratio over 2000 trials (the spread's relative error 1/sqrt(2 x 2000))."""


def _ratio(seed: int, d_over_e: float, batches: int, pixels: int = 200, trials: int = 2000) -> float:
    rng = np.random.default_rng(seed)
    truth = 1.0 + rng.random(pixels)
    e = 0.05 * truth
    image = truth + d_over_e * e * rng.choice([-1.0, 1.0], pixels)
    rmse, formula = [], []
    for _ in range(trials):
        draws = truth + e * np.sqrt(batches) * rng.standard_normal((batches, pixels))
        ref, stderr = draws.mean(axis=0), draws.std(axis=0, ddof=1) / np.sqrt(batches)
        rmse.append(image_metrics(image, ref, stderr)["rel_rmse"])
        formula.append(rmse_standard_error(image, ref, stderr, batches))
    return float(np.nanmedian(formula) / np.nanstd(rmse))


@pytest.mark.parametrize("seed", SEEDS)
def test_rmse_standard_error_matches_the_spread(seed):
    for d_over_e, batches in CASES:
        assert _ratio(seed, d_over_e, batches) == pytest.approx(1.0, abs=TOLERANCE), (d_over_e, batches)


def test_rmse_standard_error_is_nan_where_unresolved_and_needs_two_batches():
    ones = np.ones((4, 4))
    assert np.isnan(rmse_standard_error(ones, ones, np.full((4, 4), 0.1), 4))
    with pytest.raises(ValueError, match="batches"):
        rmse_standard_error(ones, ones, ones, 1)
