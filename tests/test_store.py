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


def _typed_dataset(events: int) -> xr.Dataset:
    """A Monte Carlo batch's kinds of data: int64 counters, string coordinates, float-array attributes."""
    return xr.Dataset(
        {"escaped": ("face", np.linspace(0.1, 0.6, 2)), "events": ((), np.int64(events))},
        coords={"face": ["x-", "x+"]},
        attrs={"photons": np.int64(50_000), "batch_seconds": np.array([0.25, 0.5]), "tank": "{}"},
    )


@pytest.mark.parametrize(("events", "magic"), [(4_297_177, b"CDF"), (2**40, b"\x89HD")])
def test_entries_read_back_with_the_dtypes_written(store, events, magic):
    """netCDF3 (the default format) gives int32, objects and big-endian attributes back; the store restores
    int64, fixed-width strings and native order, and writes HDF5 where an integer needs 64 bits."""
    written = _typed_dataset(events)
    store.save("demo", "ef" * 32, written)
    assert store.path("demo", "ef" * 32).read_bytes()[:3] == magic
    back = store.load("demo", "ef" * 32)
    xr.testing.assert_identical(back, written)
    assert {name: back[name].dtype for name in back.variables} == {
        name: written[name].dtype for name in written.variables
    }
    for name, value in written.attrs.items():
        assert np.asarray(back.attrs[name]).dtype == np.asarray(value).dtype, name
