"""``mspsf render-report``: scenes side by side, line 13's readings and the shortcuts, in one report."""

import json

import pytest

import mspsf  # noqa: F401
from mspsf.cli import main
from mspsf.runs.render_comparison import READINGS


def test_render_report_writes_every_table(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MSPSF_STORE", str(tmp_path / "store"))
    out = tmp_path / "report"
    argv = ["render-report", "--width", "10", "--grid", "8", "--resolution", "8", "--spp", "1",
            "--ref-spp", "4", "--ref-batches", "2", "--scenes", "haze,spot", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "[1/2] haze" in printed and "[2/2] spot" in printed
    readings = json.loads((out / "readings.json").read_text())
    assert len(readings) == 2 * len(READINGS)
    assert {r["reading"] for r in readings} == {w.label for w in READINGS}
    shortcuts = {(r["scene"], r["shortcut"]): r for r in json.loads((out / "shortcuts.json").read_text())}
    assert shortcuts["haze", "multiple skip"]["applies"] and shortcuts["spot", "light skip"]["applies"]
    page = (out / "index.html").read_text()
    assert "Readings of line 13" in page and "Modelling only what the scene needs" in page
    assert page.count("data:image/png;base64,") == 4  # per scene: side by side, scattering orders
    assert (out / "haze" / "scattering_orders.png").exists()


def test_unknown_scene_is_a_clear_error(tmp_path, capsys):
    assert main(["render-report", "--scenes", "room,teapot", "--out", str(tmp_path)]) == 2
    assert "teapot" in capsys.readouterr().err


@pytest.mark.parametrize("bad", [["--width", "0"], ["--ref-batches", "1"]])
def test_bad_sizes_are_refused(tmp_path, bad, capsys, monkeypatch):
    monkeypatch.setenv("MSPSF_STORE", str(tmp_path / "store"))
    assert main(["render-report", "--scenes", "haze", "--out", str(tmp_path), *bad]) == 2
