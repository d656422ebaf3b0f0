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


def _other_dtypes(case: str) -> xr.Dataset:
    """A batch with one more kind of data: an int64 array attribute (netCDF3 gives it back as >i4), or
    what netCDF3 would change (a 64-bit integer, an int32 or unsigned value, a list of strings)."""
    dataset = _typed_dataset(4_297_177)
    if case == "int array attribute":
        dataset.attrs["counts"] = np.array([3, 4], dtype=np.int64)
    elif case == "64-bit integer":
        dataset["events"] = ((), np.int64(2**40))
    elif case == "int32 variable":
        dataset["events"] = ((), np.int32(7))
    elif case == "unsigned attribute":
        dataset.attrs["photons"] = np.uint16(7)
    elif case == "string-list attribute":
        dataset.attrs["tallies"] = ["slice", "fluence"]
    return dataset


@pytest.mark.parametrize(
    ("case", "magic"),
    [
        ("batch", b"CDF"),
        ("int array attribute", b"CDF"),
        ("64-bit integer", b"\x89HD"),
        ("int32 variable", b"\x89HD"),
        ("unsigned attribute", b"\x89HD"),
        ("string-list attribute", b"\x89HD"),
    ],
)
def test_entries_read_back_with_the_dtypes_written(store, case, magic):
    """netCDF3 (the default format) gives int32, objects and big-endian arrays back; the store restores
    int64, fixed-width strings and native order, and writes HDF5 for data netCDF3 would change or
    refuse (its writer raised KeyError on a list of strings)."""
    written = _other_dtypes(case)
    store.save("demo", "ef" * 32, written)
    assert store.path("demo", "ef" * 32).read_bytes()[:3] == magic
    back = store.load("demo", "ef" * 32)
    xr.testing.assert_identical(back, written)
    assert {name: back[name].dtype for name in back.variables} == {
        name: written[name].dtype for name in written.variables
    }
    for name, value in written.attrs.items():
        assert np.asarray(back.attrs[name]).dtype == np.asarray(value).dtype, name
