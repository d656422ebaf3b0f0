"""The HTML report of the renderer comparison: every scene side by side with volpath, and the trade-off.

Drawn from what :func:`mspsf.render.side_by_side.compare_scene` stored: ``SCENE/metrics.json`` and
``SCENE/side_by_side.png`` under one folder, plus ``tradeoff.png`` when the trade-off benchmark ran.
Figures are embedded, so ``index.html`` stands on its own.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from mspsf.reports.html import STYLE, html_table

PARTS = ("whole", "single", "multiple")


def _image(path: Path) -> str:
    encoded = base64.b64encode(path.read_bytes()).decode()
    return f"<img alt='{html.escape(path.stem)}' src='data:image/png;base64,{encoded}'>"


def _row(scene: str, metrics: dict) -> dict:
    row: dict = {"scene": scene}
    for part in PARTS:
        row[f"{part} rel. RMSE"] = float(metrics[part]["rel_rmse"])
        row[f"{part} rel. bias"] = float(metrics[part]["rel_bias"])
    row["PSF s"] = float(metrics["psf_seconds"])
    row["volpath s"] = float(metrics["reference"]["seconds_full"])
    row["volpath spp"] = int(metrics["reference"]["spp"])
    return row


def write_render_report(folder: Path) -> Path:
    """Write ``folder/index.html`` from the scenes found in ``folder``; return its path."""
    scenes = sorted(p.parent for p in folder.glob("*/metrics.json"))
    if not scenes:
        raise ValueError(f"folder = {str(folder)!r} holds no SCENE/metrics.json; run the comparison first")
    rows = [_row(s.name, json.loads((s / "metrics.json").read_text())) for s in scenes]
    parts = [
        "<h1>mspsf: the paper's renderer beside Mitsuba volpath</h1>",
        "<p>Relative RMSE with the reference's own noise subtracted in quadrature; bias = mean relative "
        "difference. 'multiple' compares the PSF multiple-scattering image with volpath full minus "
        "volpath max_depth = 2; 'single' the single-scattering renderer with volpath max_depth = 2. "
        "Pixels that see a light are masked.</p>",
        html_table(rows, list(rows[0])),
    ]
    for scene in scenes:
        parts.append(f"<h2>{html.escape(scene.name)}</h2>{_image(scene / 'side_by_side.png')}")
    if (folder / "tradeoff.png").exists():
        parts.append(f"<h2>Error vs time</h2>{_image(folder / 'tradeoff.png')}")
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>mspsf render comparison</title>"
        f"<style>{STYLE}</style></head><body>{''.join(parts)}</body></html>"
    )
    path = folder / "index.html"
    path.write_text(page)
    return path
