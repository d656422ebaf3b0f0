"""The volpath spot check's renders are cached in the store like the Monte Carlo batches: a second run
renders nothing and reads the same images; another seed renders its own."""

import dataclasses

import numpy as np

from mspsf.runs import side_views as sv
from mspsf.runs.validation import ValidationConfig
from mspsf.store import Store


def test_spot_check_renders_are_cached_per_seed(tmp_path, monkeypatch):
    rendered = []

    def fake_render(config, seed, backend):
        rendered.append(seed)
        return np.random.default_rng(seed).random((sv.CROP_ROWS, sv.CROP_COLUMNS))

    monkeypatch.setattr(sv, "_volpath_render", fake_render)
    store = Store(tmp_path / "store")
    config = ValidationConfig()
    assert sv.uncached_volpath_renders(config, store) == sv.VOLPATH_RENDERS
    first = sv.volpath_spot_renders(config, None, store=store)
    assert len(rendered) == sv.VOLPATH_RENDERS and sv.uncached_volpath_renders(config, store) == 0
    again = sv.volpath_spot_renders(config, None, store=store)
    assert len(rendered) == sv.VOLPATH_RENDERS and np.array_equal(first, again)
    other = sv.volpath_spot_renders(dataclasses.replace(config, seed=config.seed + 1), None, store=store)
    assert len(rendered) == 2 * sv.VOLPATH_RENDERS and not np.array_equal(first, other)
