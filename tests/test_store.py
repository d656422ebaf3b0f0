"""The store reuses finished results and never reads a corrupted or half-written file as data."""

import numpy as np
import pytest
import xarray as xr

from mspsf.store import Store, content_key


@pytest.fixture
def store(tmp_path):
    return Store(tmp_path / "store")


def _dataset(value: float) -> xr.Dataset:
    return xr.Dataset({"v": ("x", np.full(4, value))}, attrs={"note": "test"})


def test_content_key_is_order_independent_and_sensitive_to_values():
    assert content_key({"a": 1, "b": [1, 2]}) == content_key({"b": [1, 2], "a": 1})
    assert content_key({"a": 1}) != content_key({"a": 2})


def test_get_or_compute_computes_once(store):
    calls = []

    def compute():
        calls.append(1)
        return _dataset(2.0)

    first = store.get_or_compute("demo", "ab" * 32, compute)
    second = store.get_or_compute("demo", "ab" * 32, compute)
    assert len(calls) == 1
    xr.testing.assert_identical(first, second)


def test_corrupted_file_is_detected_and_recomputed(store):
    key = "cd" * 32
    store.save("demo", key, _dataset(1.0))
    path = store.path("demo", key)
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    path.write_bytes(bytes(raw))
    assert not store.has("demo", key)
    assert store.load("demo", key) is None
    result = store.get_or_compute("demo", key, lambda: _dataset(3.0))
    assert float(result.v[0]) == 3.0
    assert store.has("demo", key)


def test_truncated_file_without_sidecar_is_not_data(store):
    key = "ef" * 32
    path = store.path("demo", key)
    path.parent.mkdir(parents=True)
    path.write_bytes(b"\x89HDF\r\n")  # a write interrupted before its checksum was recorded
    assert store.load("demo", key) is None
    assert not path.exists()
