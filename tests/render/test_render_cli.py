"""``mspsf render SCENE`` through add_render_arguments / main_render (as the lead wires it)."""

import argparse
import json
import math

import numpy as np
import pytest

import mspsf  # noqa: F401
from mspsf.render.cli_job import add_render_arguments, main_render, reading
from mspsf.render.weights import MSWeight


def _parse(argv):
    parser = argparse.ArgumentParser()
    add_render_arguments(parser)
    return parser.parse_args(argv)


@pytest.mark.parametrize("scene", ["room", "cloud"])
def test_render_writes_exr_png_and_timings(tmp_path, scene, capsys):
    args = _parse([scene, "--width", "16", "--height", "12", "--grid", "16", "--resolution", "16",
                   "--spp", "1", "--out", str(tmp_path)])  # fmt: skip
    assert main_render(args) == 0
    import mitsuba as mi

    for name in ("psf", "single", "multiple"):
        image = np.array(mi.Bitmap(str(tmp_path / f"{name}.exr")))
        assert image.shape[:2] == (12, 16) and np.all(np.isfinite(image))
        assert (tmp_path / f"{name}.png").exists()
    info = json.loads((tmp_path / "render.json").read_text())
    assert info["scene"] == scene and info["timings_s"]["precompute"] >= 0
    # chosen from the box's scattering optical depth (the room's 0.5 is thin) and g (the cloud's 0.85)
    assert (info["directions"], info["split_order"]) == {"room": (64, 2), "cloud": (128, 6)}[scene]
    assert info["diffuse_grid"] == [16, 16, 16]  # the diffuse grid solved on, reported
    assert "wrote" in capsys.readouterr().out


def test_unknown_scene_is_rejected_by_the_parser():
    with pytest.raises(SystemExit):
        _parse(["teapot"])


def test_compare_writes_metrics(tmp_path, monkeypatch):
    monkeypatch.setenv("MSPSF_STORE", str(tmp_path / "store"))
    args = _parse(["spot", "--width", "12", "--grid", "8", "--resolution", "8", "--spp", "1", "--compare",
                   "--ref-spp", "4", "--ref-batches", "2", "--out", str(tmp_path / "out")])  # fmt: skip
    assert main_render(args) == 0
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    for part in ("whole", "single", "multiple"):
        m = metrics[part]
        assert set(m) >= {"rel_rmse", "rel_rmse_resolved", "rel_rmse_bound", "rel_bias", "rel_bias_err"}
        # an unresolved RMSE is stored as NaN with the reference noise it is below, never as 0
        if m["rel_rmse_resolved"]:
            assert m["rel_rmse"] > 0 and math.isnan(m["rel_rmse_bound"])
        else:
            assert math.isnan(m["rel_rmse"]) and m["rel_rmse_bound"] == m["ref_noise_rmse"] > 0
    assert (tmp_path / "out" / "side_by_side.png").exists()
    assert list((tmp_path / "store" / "render").glob("ref_*.npz"))  # the references were cached


def test_weight_flags_reach_the_settings(tmp_path, monkeypatch):
    seen = []
    import mspsf.render.renderer as renderer

    real = renderer.render

    def spy(scene, settings, on_phase=None):
        seen.append(settings)
        return real(scene, settings, on_phase)

    monkeypatch.setattr(renderer, "render", spy)
    args = _parse(["haze", "--width", "8", "--grid", "8", "--resolution", "8", "--spp", "1", "--reading",
                   "paper", "--source", "eq16", "--out", str(tmp_path)])  # fmt: skip
    assert main_render(args) == 0
    assert seen[0].ms_weight == MSWeight.paper("eq16")


def test_unknown_reading_is_refused():
    with pytest.raises(ValueError, match="reading"):
        reading("printed")
