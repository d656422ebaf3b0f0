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
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import xarray as xr
from tqdm import tqdm

from mspsf.reports.claims_figure import CAPTION as CLAIMS_CAPTION
from mspsf.reports.claims_figure import TITLE as CLAIMS_TITLE
from mspsf.reports.claims_figure import figure_claims
from mspsf.reports.figures import ALL_FIGURES, CAPTIONS
from mspsf.reports.fit_quality import fit_quality_section

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1200px; margin: 1em auto; color: #222; }
h1 { font-size: 1.4em; margin: 0.3em 0; } p.verdict { font-size: 1.15em; margin: 0.4em 0; }
#claims td, #claims th { padding: 0.1em 0.5em; text-align: left; } #claims { margin: 0.4em 0; }
td.line { color: #555; font-style: italic; } p.about { font-size: 0.85em; color: #444; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f3f3f3; } td.text { text-align: left; }
.pass { color: #176617; font-weight: bold; } .fail { color: #b01515; font-weight: bold; }
img { max-width: 100%; } code { background: #f3f3f3; padding: 0 0.2em; }
figure { margin: 1.5em 0; } figcaption { font-size: 0.9em; max-width: 900px; color: #333; }
"""


def _cell(value: Any) -> str:
    if isinstance(value, bool):
        return f'<td class="{"pass" if value else "fail"}">{"pass" if value else "FAIL"}</td>'
    if isinstance(value, float):
        return f"<td>{'nan' if math.isnan(value) else f'{value:.4g}'}</td>"
    if value is None:
        return "<td></td>"
    return f'<td class="text">{html.escape(str(value))}</td>'


def _row(row: dict[str, Any], columns: list[str]) -> str:
    """One table row; a row with a ``line`` (text) shows it in one cell across the columns it lacks."""
    if "line" not in row:
        return "<tr>" + "".join(_cell(row.get(c)) for c in columns) + "</tr>"
    shown = [c for c in columns if c in row]
    span = len(columns) - len(shown)
    line = f'<td class="text line" colspan="{span}">{html.escape(str(row["line"]))}</td>'
    return "<tr>" + "".join(_cell(row[c]) for c in shown) + line + "</tr>"


def html_table(rows: list[dict[str, Any]], columns: list[str], table_id: str = "") -> str:
    """An HTML table of ``rows`` (dicts) with the given column keys; booleans show pass/FAIL; a row
    with a ``line`` key spans it over the columns it has no value for (e.g. why a claim has no value)."""
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join(_row(row, columns) for row in rows)
    attribute = f" id='{html.escape(table_id)}'" if table_id else ""
    return f"<table{attribute}><tr>{head}</tr>{body}</table>"


MapPieces = Callable[[Callable[..., Any], Sequence[tuple[Any, ...]], Callable[[int], Any]], list]
"""``map_pieces(function, calls, on_done)``: ``[function(*args) for args in calls]``, calling
``on_done(i)`` as call ``i`` finishes."""


def _figure_png(figure: plt.Figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    plt.close(figure)
    return buffer.getvalue()


def figure_png(name: str, data: Any) -> bytes:
    """The PNG of figure ``name`` (a key of :data:`mspsf.reports.figures.ALL_FIGURES`, or ``"claims"``
    drawn from the claims rows) drawn from ``data``; module-level, so a worker process can draw it."""
    return _figure_png(figure_claims(data) if name == "claims" else ALL_FIGURES[name](data))


def _figure(run_dir: Path, name: str, png: bytes) -> str:
    """Save one figure's PNG beside the report and return its embedded HTML: its title, the image and
    its caption (:data:`mspsf.reports.figures.CAPTIONS`), naming the PNG file."""
    (run_dir / f"{name}.png").write_bytes(png)
    encoded = base64.b64encode(png).decode()
    title, caption = CAPTIONS[name]
    return (
        f"<figure><h3>{html.escape(title)}</h3><img alt='{name}' src='data:image/png;base64,{encoded}'>"
        f"<figcaption>{html.escape(caption)} <i>({name}.png)</i></figcaption></figure>"
    )


def _section(section: dict[str, Any], folded: bool, table_id: str = "") -> str:
    """A report section: title, text and table; ``folded`` puts it in a collapsed ``<details>``."""
    body = f"<p>{html.escape(section['text'])}</p>" if section.get("text") else ""
    if section.get("rows"):
        body += html_table(section["rows"], section["columns"], table_id)
    title = html.escape(section["title"])
    if folded:
        return f"<details><summary><b>{title}</b></summary>{body}</details>"
    return f"<h2>{title}</h2>{body}"


def _claims_figure(run_dir: Path, png: bytes) -> str:
    """The claims figure (:mod:`mspsf.reports.claims_figure`) saved as ``claims.png`` and embedded."""
    (run_dir / "claims.png").write_bytes(png)
    encoded = base64.b64encode(png).decode()
    return (
        f"<figure id='claims-figure'><img alt='claims' src='data:image/png;base64,{encoded}'>"
        f"<figcaption><b>{html.escape(CLAIMS_TITLE)}.</b> {html.escape(CLAIMS_CAPTION)} "
        "<i>(claims.png)</i></figcaption></figure>"
    )


def _verdict(summary: dict[str, Any]) -> str:
    """The verdict line (PASS or FAIL with its counts) and the run's failures, if any."""
    status = "pass" if summary["passed"] else "fail"
    parts = [f"<p id='verdict' class='verdict {status}'>{html.escape(summary['verdict'])}</p>"]
    if summary["failures"]:
        items = "".join(f"<li>{html.escape(f)}</li>" for f in summary["failures"])
        parts.append(f"<ul class='fail'>{items}</ul>")
    return "".join(parts)


def write_report(
    run_dir: Path,
    summary: dict[str, Any],
    analysis: xr.Dataset,
    progress: bool = False,
    map_pieces: MapPieces | None = None,
) -> Path:
    """Write ``index.html``, ``summary.json`` and the figures' PNGs into ``run_dir``; return the HTML path.

    The page reads top-down. The first screen: the verdict line (``summary["verdict"]``) and its
    failures, the first section (the compact claims table) and the claims figure drawn from
    ``summary["claims"]``. Below them how well the paper's form fits the widths behind s0 and k
    (:mod:`mspsf.reports.fit_quality`, from ``analysis`` and ``summary["config"]``; its rows are added
    to ``summary.json`` as ``fit_quality``), the second section (every claim row) folded, the run's
    provenance and what a pass means, the paper's figures (names starting ``fig``, in the paper's order
    1, 3, 4, 5, each with its title and caption), then every other section and figure folded in
    ``<details>``. ``progress`` shows a bar over the figures on stderr. The figures are drawn by
    ``map_pieces(function, calls, on_done)`` (e.g. :meth:`mspsf.runs.analysis_pool.AnalysisPool.map`,
    one figure per worker), else here one after the other.
    """
    run_dir.mkdir(parents=True, exist_ok=True)
    fit_quality = fit_quality_section(analysis, summary["config"])
    summary = {**summary, "fit_quality": fit_quality["rows"]}
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=True, default=str))
    parts = [f"<h1>mspsf validation report <code>{html.escape(summary['run_id'])}</code></h1>"]
    parts.append(_verdict(summary))
    bar = tqdm(total=len(ALL_FIGURES) + 1, desc="figures", disable=not progress, file=sys.stderr)
    calls = [("claims", summary["claims"]), *((name, analysis) for name in ALL_FIGURES)]
    with bar:
        if map_pieces is not None:
            pngs = map_pieces(figure_png, calls, lambda _: bar.update())
        else:
            pngs = []
            for call in calls:
                pngs.append(figure_png(*call))
                bar.update()
    claims_png, *figure_pngs = pngs
    first, every, *rest = summary["sections"]
    parts.append(_section(first, folded=False, table_id="claims"))
    parts.append(_claims_figure(run_dir, claims_png))
    parts.append(_section(fit_quality, folded=False))
    parts.append(_section(every, folded=True))
    parts.append(
        f"<p class='about'>code version <code>{html.escape(summary['code_version'])}</code>, created "
        f"{html.escape(summary['created'])}. {html.escape(summary.get('pass_meaning', ''))}</p>"
    )
    drawn = {name: _figure(run_dir, name, png) for name, png in zip(ALL_FIGURES, figure_pngs, strict=True)}
    parts.append("<h2>The paper's figures</h2>")
    parts.extend(html_figure for name, html_figure in drawn.items() if name.startswith("fig"))
    parts.append("<h2>Details</h2>")
    parts.extend(_section(section, folded=True) for section in rest)
    others = "".join(html_figure for name, html_figure in drawn.items() if not name.startswith("fig"))
    parts.append(
        f"<details><summary><b>Convergence and the two references (figures)</b></summary>{others}</details>"
    )
    page = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>mspsf {html.escape(summary['run_id'])}"
        f"</title><style>{STYLE}</style></head><body>{''.join(parts)}</body></html>"
    )
    path = run_dir / "index.html"
    path.write_text(page)
    return path
