"""The HTML report's figure section: titles and captions, the paper's order (issue 26, item 8)."""

from __future__ import annotations

import html

from mspsf.reports.figures import ALL_FIGURES, CAPTIONS
from mspsf.reports.html import write_report


def _summary() -> dict:
    section = {"title": "The claims", "text": "claims", "columns": ["claim"], "rows": [{"claim": "x"}]}
    details = {"title": "Details table", "text": "more", "columns": ["a"], "rows": [{"a": 1.0}]}
    return {
        "run_id": "test-run",
        "code_version": "0",
        "created": "2026-12-20T12:00:00",
        "passed": True,
        "pass_meaning": "",
        "failures": [],
        "sections": [section, details],
    }


def test_figures_have_captions_in_the_papers_order(analysis, tmp_path):
    page = write_report(tmp_path, _summary(), analysis).read_text()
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
