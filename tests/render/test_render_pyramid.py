"""The light pyramid: each level's Gaussian width is the one it claims (blur a delta, measure)."""

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.pyramid import build_pyramid


def _moments(level, h):
    x = (np.arange(level.shape[0]) + 0.5) * h
    m = level.astype(np.float64).sum(axis=(1, 2))
    mean = (m * x).sum() / m.sum()
    return m.sum(), mean, np.sqrt((m * (x - mean) ** 2).sum() / m.sum())


def test_delta_second_moment_matches_claimed_width_per_level():
    n = 64
    volume = np.zeros((n, n, n))
    volume[32, 32, 32] = 1.0  # a delta at the voxel centred at 32.5 h0
    h0 = 2.0
    pyr = build_pyramid(volume, h0, max_width=1e9)
    checked = 0
    for k, (level, h, width) in enumerate(zip(pyr.levels, pyr.h, pyr.widths, strict=True)):
        assert h == h0 * 2**k
        assert width == pytest.approx(h0 * np.sqrt(4.0**k - 1.0))
        if k == 0 or 4 * width > n * h0 / 2:  # skip the levels where the edges truncate the Gaussian
            continue
        mass, mean, sd = _moments(level, h)
        assert mass * 8**k == pytest.approx(1.0, rel=1e-4)  # intensities: the average is kept
        assert mean == pytest.approx(32.5 * h0, abs=1e-3 * h0)
        assert sd == pytest.approx(width, rel=2e-3)
        checked += 1
    assert checked >= 3


def test_levels_stop_at_the_largest_width_or_one_voxel():
    pyr = build_pyramid(np.ones((16, 16, 16)), 1.0, max_width=5.0)
    assert pyr.widths[-1] >= 5.0 > pyr.widths[-2]
    assert len(build_pyramid(np.ones((16, 8, 4)), 1.0, max_width=1e9).levels) == 5  # 16 -> 1
    assert len(build_pyramid(np.ones((8, 8, 8)), 1.0, max_width=0.0).levels) == 1
