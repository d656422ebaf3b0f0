"""The HTML report's layout: the first screen's order (issue 23) and the figures' titles, captions and
the paper's order (issue 26, item 8)."""

from __future__ import annotations

import html
import json

from mspsf.reports.figures import ALL_FIGURES, CAPTIONS
from mspsf.reports.fit_quality import TITLE as FIT_TITLE
from mspsf.reports.html import write_report


def test_figures_have_captions_in_the_papers_order(analysis, report_summary, tmp_path):
    page = write_report(tmp_path, report_summary, analysis).read_text()
    positions = []
    for name in ALL_FIGURES:
        title, caption = CAPTIONS[name]
        assert f"<h3>{html.escape(title)}</h3>" in page, name
        assert f"<figcaption>{html.escape(caption)}" in page, name
        assert f"<h3>{name}</h3>" not in page  # the heading is no file name
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
        positions.append(page.index(f"alt='{name}'"))
    paper = [page.index(f"alt='{name}'") for name in ("fig1_side_views", "fig3_slice", "fig4_profiles_fwhm",
                                                      "fig5_attenuation")]  # fmt: skip
    assert paper == sorted(paper)
    assert max(paper) < page.index("<h2>Details</h2>") < min(set(positions) - set(paper))


def test_the_page_opens_with_the_verdict_the_compact_table_and_the_claims_figure(
    analysis, report_summary, tmp_path
):
    """In the page's order: the verdict line, the compact table (one line, spanning three columns, for
    a claim without a value), the claims figure (saved as claims.png), the fit of the paper's form
    (its rows also in summary.json), every claim row folded, then the paper's figures."""
    page = write_report(tmp_path, report_summary, analysis).read_text()
    order = [
        page.index("id='verdict'"),
        page.index("<table id='claims'>"),
        page.index("<figure id='claims-figure'>"),
        page.index(f"<h2>{html.escape(FIT_TITLE)}</h2>"),
        page.index("<details><summary><b>Every claim row"),
        page.index("alt='fig1_side_views'"),
    ]
    assert order == sorted(order)
    assert page.index("<table") == order[1]  # the compact table is the page's first
    compact = page[order[1] : page.index("</table>", order[1])]
    assert compact.count("<tr>") == 1 + 13
    assert compact.count('colspan="3">no value: fit range [200, 174] mm is empty') == 2
    assert "nan" not in compact.lower()
    assert (tmp_path / "claims.png").stat().st_size > 1000
    stored = json.loads((tmp_path / "summary.json").read_text())
    assert [row["b [1/mm]"] for row in stored["fit_quality"]] == [0.05, 0.1, 0.2, 0.4611]


def test_figures_drawn_on_worker_processes_are_the_same_files(analysis, report_summary, tmp_path):
    """The validation draws the figures on its analysis pool's workers: the same PNG bytes and page."""
    from mspsf.runs.analysis_pool import AnalysisPool

    here = write_report(tmp_path / "here", report_summary, analysis).read_text()
    with AnalysisPool(2) as pool:
        there = write_report(tmp_path / "workers", report_summary, analysis, map_pieces=pool.map).read_text()
    assert here == there
    for name in ["claims", *ALL_FIGURES]:
        assert (tmp_path / "here" / f"{name}.png").read_bytes() == (
            tmp_path / "workers" / f"{name}.png"
        ).read_bytes()
