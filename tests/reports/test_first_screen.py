"""What a reader sees first: the report rendered by a real browser (headless Chromium, 1400x1000).

The report is written from the made-up analysis dataset and claim rows of ``conftest.py`` (no
simulation), opened by Debian's ``chromium`` with a probe script appended to a copy of the page, and
the probe's layout read back from ``--dump-dom``: the verdict line, the whole of the page's first table
(the compact claims table) and at least :data:`FIGURE_SHOWN` pixels of the claims figure lie within the
viewport, and no table cell in it reads 'nan'. On the report layout before issue 23 (the pass
paragraph, then the 76 flat claim rows with 'nan nan nan unresolved') it fails on all four: no verdict
line, a first table running to 3439 px of a 913 px viewport, no claims figure, 36 cells reading 'nan'.
Skipped where ``chromium`` is not installed (Debian: ``apt-get install -y chromium``; as root it needs
``--no-sandbox``, which this test adds).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from mspsf.reports.html import write_report

CHROMIUM = shutil.which("chromium")
WINDOW = (1400, 1000)
FIGURE_SHOWN = 150
"""Pixels of the claims figure's image that must be on the first screen (its panels' titles and tops)."""
PROBE = """<script>
window.addEventListener('load', () => {
  const box = (selector) => {
    const el = document.querySelector(selector);
    if (!el) return null;
    const r = el.getBoundingClientRect();
    return {top: r.top, bottom: r.bottom, text: el.innerText};
  };
  const seen = (selector) => Array.from(document.body.querySelectorAll(selector)).filter((el) => {
    const r = el.getBoundingClientRect();
    return r.height > 0 && r.top < window.innerHeight;
  }).map((el) => el.innerText);
  const probe = {height: window.innerHeight, width: window.innerWidth,
                 seen: seen('h1, h2, p, li, th, td, figcaption, summary'), cells: seen('td'),
                 verdict: box('#verdict'), table: box('table'), figure: box("img[alt='claims']")};
  const pre = document.createElement('pre');
  pre.id = 'probe';
  pre.textContent = JSON.stringify(probe);
  document.body.appendChild(pre);
});
</script>"""


def first_screen(page: Path) -> dict:
    """The probe's layout of ``page`` in headless Chromium at :data:`WINDOW` (CSS pixels): the viewport's
    height and width, the text of every element (``seen``) and table cell (``cells``) that starts
    within it, and the boxes of the verdict line, the page's first table and the claims figure's image
    (None where the page has none)."""
    probed = page.with_name("probe.html")
    probed.write_text(page.read_text().replace("</body>", PROBE + "</body>"))
    sandbox = ["--no-sandbox"] if os.geteuid() == 0 else []
    command = [CHROMIUM, "--headless", *sandbox, "--disable-gpu", "--hide-scrollbars",
               f"--window-size={WINDOW[0]},{WINDOW[1]}", "--virtual-time-budget=10000", "--dump-dom",
               probed.as_uri()]  # fmt: skip
    dom = subprocess.run(command, capture_output=True, text=True, timeout=120, check=True).stdout
    found = re.search(r'<pre id="probe">(.*?)</pre>', dom, re.DOTALL)
    assert found, f"the probe did not run: {dom[-500:]}"
    return json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&"))


def screen_problems(screen: dict) -> list[str]:
    """What the first screen lacks: each a line (empty when it holds what it must)."""
    height, problems = screen["height"], []
    verdict, table, figure = screen["verdict"], screen["table"], screen["figure"]
    if verdict is None or verdict["bottom"] > height or not re.match(r"(PASS|FAIL):", verdict["text"]):
        problems.append(f"no verdict line on the first screen: {verdict}")
    if table is None or table["bottom"] > height:
        problems.append(f"the compact claims table does not end on the first screen ({height} px): {table}")
    if figure is None or figure["top"] > height - FIGURE_SHOWN:
        problems.append(f"under {FIGURE_SHOWN} px of the claims figure on the first screen: {figure}")
    nan = [text for text in screen["cells"] if re.search(r"\bnan\b", text, re.IGNORECASE)]
    if nan:
        problems.append(f"{len(nan)} table cells on the first screen read 'nan', e.g. {nan[0][:80]!r}")
    return problems


@pytest.mark.skipif(
    CHROMIUM is None, reason="Debian's chromium is not installed (apt-get install -y chromium)"
)
def test_the_first_screen_shows_the_verdict_the_claims_table_and_the_claims_figure(
    analysis, report_summary, tmp_path
):
    screen = first_screen(write_report(tmp_path, report_summary, analysis))
    assert (screen["width"], screen["height"]) <= WINDOW and screen["height"] > 0.8 * WINDOW[1]
    assert screen_problems(screen) == []
    assert any("no value: fit range [200, 174] mm is empty" in text for text in screen["seen"])
