"""The claims figure (mspsf.reports.claims_figure) drawn from claim rows: s0 and k against b, c_eff / c
against its fit ranges, each point with its interval, the paper's values as lines.

The paper's values are typed here from the paper (section 3.3: s0 = 8 mean free paths; section 3.2:
k = 2/3; section 3.3 and Fig. 5: c_eff about 0.45 c for the densest medium), not read from the code."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_hex
from matplotlib.container import ErrorbarContainer

from mspsf.reports.claims_figure import VERDICT_COLOURS, figure_claims

PAPER = {"s0": 8.0, "k": 2.0 / 3.0, "c_eff": 0.45}


@pytest.fixture(scope="module")
def axes(claim_rows):
    figure = figure_claims(claim_rows)
    figure.canvas.draw()
    return figure.axes


def _errorbars(ax) -> list[tuple[float, float, float, float]]:
    """(x, y, low, high) of every error bar in ``ax``."""
    bars = []
    for container in ax.containers:
        assert isinstance(container, ErrorbarContainer)
        x, y = (float(v[0]) for v in container.lines[0].get_data())
        (segments,) = [c.get_segments() for c in container.lines[2]]
        bars.append((x, y, float(segments[0][0][1]), float(segments[0][1][1])))
    return bars


def _paper_line(ax) -> float:
    (line,) = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    return float(line.get_ydata()[0])


def test_the_papers_values_are_the_dashed_lines(axes):
    assert [_paper_line(ax) for ax in axes] == pytest.approx([PAPER["s0"], PAPER["k"], PAPER["c_eff"]])


def test_s0_and_k_of_the_default_estimator_against_b_with_their_intervals(axes, claim_rows):
    for ax, claim in zip(axes[:2], ("s0", "k"), strict=True):
        rows = [r for r in claim_rows if r["claim"].startswith(claim) and "(default)" in r["definition"]]
        expected = [
            (r["b [1/mm]"], r["measured"], r["low"], r["high"]) for r in rows if np.isfinite(r["measured"])
        ]
        np.testing.assert_allclose(_errorbars(ax), expected)
        assert ax.get_xscale() == "log"
        assert "no value at b = 0.05" in ax.get_xlabel()
        colours = {to_hex(c.lines[0].get_color()) for c in ax.containers}
        assert colours == {to_hex(VERDICT_COLOURS["inconsistent"])}  # every row of the fixture


def test_c_eff_over_c_is_drawn_over_each_fit_range(axes, claim_rows):
    rows = [r for r in claim_rows if r["claim"].startswith("c_eff")]
    ranges = [c for c in axes[2].collections if c.get_gid() == "fit range"]
    spans = sorted((float(s[0][0]), float(s[1][0]), float(s[0][1])) for c in ranges for s in c.get_segments())
    expected = sorted((r["fit from [mm]"], r["fit to [mm]"], r["measured"]) for r in rows)
    np.testing.assert_allclose(spans, expected)
    middles = sorted(x for x, *_ in _errorbars(axes[2]))
    assert middles == pytest.approx(sorted((r["fit from [mm]"] + r["fit to [mm]"]) / 2 for r in rows))
