"""The self-contained HTML report and its machine-readable ``summary.json``.

The report is written from a summary dictionary (plain JSON types) and the analysis dataset; the
figures are embedded as base64 PNG and also saved beside ``index.html``.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import sys
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import xarray as xr
from tqdm import tqdm

from mspsf.reports.figures import ALL_FIGURES

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1200px; margin: 2em auto; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f3f3f3; } td.text { text-align: left; }
.pass { color: #176617; font-weight: bold; } .fail { color: #b01515; font-weight: bold; }
img { max-width: 100%; } code { background: #f3f3f3; padding: 0 0.2em; }
"""


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return f'<td class="{"pass" if value else "fail"}">{"pass" if value else "FAIL"}</td>'
    if isinstance(value, float):
        return f"<td>{'nan' if math.isnan(value) else f'{value:.4g}'}</td>"
    if value is None:
        return "<td></td>"
    return f'<td class="text">{html.escape(str(value))}</td>'


def html_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    """An HTML table of ``rows`` (dicts) with the given column keys; booleans show pass/FAIL."""
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(_cell(row.get(c)) for c in columns) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _figure_png(figure: plt.Figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    plt.close(figure)
    return buffer.getvalue()


def write_report(
    run_dir: Path, summary: dict[str, Any], analysis: xr.Dataset, progress: bool = False
) -> Path:
    """Write ``index.html``, ``summary.json`` and the figures' PNGs into ``run_dir``; return the HTML path.

    ``progress`` shows a bar over the figures on stderr.
    """
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=True, default=str))
    parts = [f"<h1>mspsf validation report <code>{html.escape(summary['run_id'])}</code></h1>"]
    parts.append(
        f"<p>code version <code>{html.escape(summary['code_version'])}</code>, created "
        f"{html.escape(summary['created'])}, status: "
        f"<span class='{'pass' if summary['passed'] else 'fail'}'>"
        f"{'all checks pass' if summary['passed'] else 'some checks FAIL'}</span></p>"
    )
    for section in summary["sections"]:
        parts.append(f"<h2>{html.escape(section['title'])}</h2>")
        if section.get("text"):
            parts.append(f"<p>{html.escape(section['text'])}</p>")
        if section.get("rows"):
            parts.append(html_table(section["rows"], section["columns"]))
    parts.append("<h2>Figures</h2>")
    for name, draw in tqdm(ALL_FIGURES.items(), desc="figures", disable=not progress, file=sys.stderr):
        png = _figure_png(draw(analysis))
        (run_dir / f"{name}.png").write_bytes(png)
        encoded = base64.b64encode(png).decode()
        parts.append(f"<h3>{html.escape(name)}</h3><img alt='{name}' src='data:image/png;base64,{encoded}'>")
    page = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>mspsf {html.escape(summary['run_id'])}"
        f"</title><style>{STYLE}</style></head><body>{''.join(parts)}</body></html>"
    )
    path = run_dir / "index.html"
    path.write_text(page)
    return path
