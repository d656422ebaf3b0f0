"""The HTML report of the renderer comparison: every scene side by side with volpath, and the trade-off.

Drawn from what ``mspsf render-report`` (:mod:`mspsf.runs.render_comparison`) stored under one folder:
``SCENE/metrics.json`` and ``SCENE/side_by_side.png`` per scene, ``readings.json`` (line 13's readings)
and ``shortcuts.json`` when present, and ``tradeoff.png`` when the trade-off benchmark ran. Figures
are embedded, so ``index.html`` stands on its own.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Callable
from pathlib import Path

from mspsf.render.compare import rmse_text
from mspsf.reports.html import STYLE, html_table

PARTS = ("whole", "single", "multiple")


def _image(path: Path) -> str:
    encoded = base64.b64encode(path.read_bytes()).decode()
    return f"<img alt='{html.escape(path.stem)}' src='data:image/png;base64,{encoded}'>"


def _rmse(part: dict) -> float | str:
    """The noise-corrected RMSE, or the words saying it is below the reference noise."""
    return float(part["rel_rmse"]) if part.get("rel_rmse_resolved", True) else rmse_text(part)


def _row(scene: str, metrics: dict) -> dict:
    row: dict = {"scene": scene}
    for part in PARTS:
        row[f"{part} rel. RMSE"] = _rmse(metrics[part])
        row[f"{part} rel. bias"] = float(metrics[part]["rel_bias"])
    row["PSF s"] = float(metrics["psf_seconds"])
    row["volpath s"] = float(metrics["reference"]["seconds_full"])
    row["volpath spp"] = int(metrics["reference"]["spp"])
    return row


def _readings_rows(rows: list[dict]) -> list[dict]:
    out = []
    for r in rows:
        row = {"scene": r["scene"], "reading of line 13": r["reading"]}
        for part in ("whole", "multiple"):
            row[f"{part} rel. RMSE"] = _rmse(r[part])
            row[f"{part} rel. bias"] = float(r[part]["rel_bias"])
        out.append(row)
    return out


def _shortcut_rows(rows: list[dict]) -> list[dict]:
    out = []
    for r in rows:
        row = {"scene": r["scene"], "shortcut": r["shortcut"], "taken": "yes" if r["applies"] else "no"}
        if r["applies"]:
            row |= {"seconds with": float(r["seconds with"]), "seconds without": float(r["seconds without"]),
                    "time saved": 1.0 - float(r["seconds with"]) / float(r["seconds without"]),
                    "image change (rel. RMSE)": float(r["image change"])}  # fmt: skip
        out.append(row)
    return out


def _json_section(
    path: Path,
    to_rows: Callable[[list[dict]], list[dict]],
    title: str,
    text: str,
    columns: list[str] | None = None,
) -> list[str]:
    """A titled table of the rows stored in ``path`` (nothing when the file is absent)."""
    if not path.exists():
        return []
    rows = to_rows(json.loads(path.read_text()))
    table = html_table(rows, columns or list(rows[0]))
    return [f"<h2>{html.escape(title)}</h2><p>{html.escape(text)}</p>", table]


def _tradeoff_caption(folder: Path) -> str:
    path = folder / "tradeoff.json"
    if not path.exists():
        return ""
    first = next(iter(json.loads(path.read_text()).values()), {})
    if "pixels" not in first:
        return ""
    w, h = first["pixels"]
    return (
        f"<p>From benchmarks/render_tradeoff.py at {w}x{h} pixels against its own volpath reference of "
        f"{first['reference_spp']} spp; volpath's error fitted as A / sqrt(seconds).</p>"
    )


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
    parts += _json_section(
        folder / "readings.json",
        _readings_rows,
        "Readings of line 13's weight",
        "The named readings (docs/renderer.md), each with its own source (eq. 17: L blurred, b at the "
        "sample; eq. 16: b L blurred): 'paper': Algorithm 2 as printed; 'both_legs': the similarity "
        "transport kappa = a + b(1 - g) on both legs with P_MS, which counts the camera leg's events twice "
        "near a small light; 'corrected': the similarity transport on the light leg, the camera leg exact, "
        "the Poisson-HG angular table with the event at the sample, and no diffuse light (too dark in dense "
        "media); the default ('ordinates', the main table above) splits every event delta-Eddington style "
        "(the share g^2 stays in the forward part, collimated) and solves the rest of the scattered light "
        "by discrete ordinates. The readings retired in issue 24 and their numbers are in "
        "docs/renderer.md. Same references for every row; nothing is fitted.",
    )
    parts += _json_section(
        folder / "shortcuts.json",
        _shortcut_rows,
        "Modelling only what the scene needs",
        "Each shortcut the renderer took, timed with and without it (fastest of 3), and how much the "
        "image changed.",
        ["scene", "shortcut", "taken", "seconds with", "seconds without", "time saved",
         "image change (rel. RMSE)"],
    )  # fmt: skip
    for scene in scenes:
        parts.append(f"<h2>{html.escape(scene.name)}</h2>{_image(scene / 'side_by_side.png')}")
        if (scene / "scattering_orders.png").exists():
            parts.append(_image(scene / "scattering_orders.png"))
    if (folder / "tradeoff.png").exists():
        parts.append(f"<h2>Error vs time</h2>{_tradeoff_caption(folder)}{_image(folder / 'tradeoff.png')}")
    page = (
        "<!doctype html><html><head><meta charset='utf-8'><title>mspsf render comparison</title>"
        f"<style>{STYLE}</style></head><body>{''.join(parts)}</body></html>"
    )
    path = folder / "index.html"
    path.write_text(page)
    return path
