"""Cross-section profiles of a (z, x) tally."""

from __future__ import annotations

import numpy as np
import pytest

from mspsf.validate import bin_edges, cross_section, cross_sections, subtract_uncollided


def linear_tally() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = np.arange(20.0) + 0.5  # 1 mm bins on [0, 20]
    z = np.linspace(-3.0, 3.0, 7)
    tally = np.outer(np.ones_like(z), x)  # value = x at every z
    return tally, x, z


def test_average_over_the_window() -> None:
    tally, x, z = linear_tally()
    p = cross_section(tally, x, z, 10.0, window=4.0)  # centres within 2 mm of 10: 8.5 .. 11.5
    assert (p.n_bins, p.x_low, p.x_high) == (4, 8.5, 11.5)
    np.testing.assert_allclose(p.values, 10.0)
    default = cross_section(tally, x, z, 10.5)  # 3 bins: 9.5, 10.5, 11.5
    assert default.n_bins == 3 and default.values[0] == pytest.approx(10.5)
    nearest = cross_section(tally, x, z, 10.2, window=0.0)
    assert nearest.n_bins == 1 and nearest.x_low == 10.5


def test_leading_batch_axes_are_kept() -> None:
    tally, x, z = linear_tally()
    batches = np.stack([tally, 2 * tally, 3 * tally])
    values, reasons = cross_sections(batches, x, z, [5.5, 15.5])
    assert values.shape == (3, 2, z.size) and reasons == ("", "")
    np.testing.assert_allclose(values[:, 0, 0], [5.5, 11.0, 16.5])


@pytest.mark.parametrize("distance", [-1.0, 20.5, np.inf, np.nan])
def test_distance_outside_the_tally_gives_nan_and_a_reason(distance: float) -> None:
    tally, x, z = linear_tally()
    p = cross_section(tally, x, z, distance)
    assert not p.ok and np.all(np.isnan(p.values)) and p.n_bins == 0
    assert "outside" in p.reason or "not finite" in p.reason


def test_edges_of_the_range_are_inside() -> None:
    tally, x, z = linear_tally()
    assert cross_section(tally, x, z, 0.0).ok and cross_section(tally, x, z, 20.0).ok


def test_shape_errors_name_the_parameter() -> None:
    tally, x, z = linear_tally()
    with pytest.raises(ValueError, match="tally"):
        cross_section(tally.T, x, z, 5.0)
    with pytest.raises(ValueError, match="x"):
        cross_section(tally, x[::-1], z, 5.0)
    with pytest.raises(ValueError, match="window"):
        cross_section(tally, x, z, 5.0, window=-1.0)
    with pytest.raises(ValueError, match="distances"):
        cross_sections(tally, x, z, [[1.0]])
    with pytest.raises(ValueError, match="uncollided"):
        subtract_uncollided(np.ones(3), np.ones(4))


def test_bin_edges_and_subtraction() -> None:
    np.testing.assert_allclose(bin_edges([1.0, 2.0, 4.0]), [0.5, 1.5, 3.0, 5.0])
    np.testing.assert_allclose(subtract_uncollided([[3.0, 1.0]], [[1.0, 1.0]]), [[2.0, 0.0]])
