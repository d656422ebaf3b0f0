"""The renderer comparison's HTML report is built from the stored per-scene metrics and figures."""

import json

import matplotlib.pyplot as plt
import pytest

from mspsf.reports.render_report import write_render_report


def _scene(folder, name, rmse):
    scene = folder / name
    scene.mkdir(parents=True)
    part = {"rel_rmse": rmse, "rel_bias": -0.5}
    metrics = {
        "whole": part,
        "single": part,
        "multiple": part,
        "psf_seconds": 0.25,
        "reference": {"seconds_full": 50.0, "spp": 2048},
    }
    (scene / "metrics.json").write_text(json.dumps(metrics))
    fig = plt.figure(figsize=(1, 1))
    fig.savefig(scene / "side_by_side.png")
    plt.close(fig)


def test_report_lists_every_scene_with_its_metrics(tmp_path):
    _scene(tmp_path, "plume", 0.4321)
    _scene(tmp_path, "room", 0.8765)
    page = write_render_report(tmp_path).read_text()
    assert page.count("<h2>") == 2
    assert "0.4321" in page and "0.8765" in page
    assert page.count("data:image/png;base64,") == 2


def test_empty_folder_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match=r"metrics\.json"):
        write_render_report(tmp_path)


def test_tradeoff_figure_is_captioned_with_its_own_size(tmp_path):
    _scene(tmp_path, "room", 0.5)
    fig = plt.figure(figsize=(1, 1))
    fig.savefig(tmp_path / "tradeoff.png")
    plt.close(fig)
    (tmp_path / "tradeoff.json").write_text(json.dumps({"room": {"pixels": [48, 48], "reference_spp": 1024}}))
    page = write_render_report(tmp_path).read_text()
    assert "Error vs time" in page and "48x48 pixels" in page and "1024 spp" in page
