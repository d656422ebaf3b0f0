"""A content-addressed cache of results on disk.

Each result is an xarray Dataset saved as NetCDF under a key that is the SHA-256 of a canonical JSON
description of what produced it (scene, photons, seed, tallies, engine revision). Files are written
atomically (temporary file, fsync, rename) and listed with their own SHA-256 in a small JSON sidecar
written after the data, so an interrupted write or a corrupted file is detected on load and the
result recomputed, never read as data.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import xarray as xr

STORE_ENV = "MSPSF_STORE"
log = logging.getLogger(__name__)


def content_key(description: dict[str, Any]) -> str:
    """SHA-256 (hex) of ``description`` as canonical JSON (sorted keys, no whitespace).

    >>> content_key({"b": 0.1, "seed": 1}) == content_key({"seed": 1, "b": 0.1})
    True
    """
    text = json.dumps(description, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _write_atomically(path: Path, write: Callable[[Path], None]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


class Store:
    """Results on disk under ``root`` (default ``$MSPSF_STORE`` or ``./store``), one file per key.

    >>> import tempfile, xarray as xr
    >>> store = Store(tempfile.mkdtemp())
    >>> key = content_key({"example": 1})
    >>> ds = store.get_or_compute("demo", key, lambda: xr.Dataset({"v": ("x", [1.0, 2.0])}))
    >>> store.has("demo", key)
    True
    """

    def __init__(self, root: str | os.PathLike[str] | None = None) -> None:
        self.root = Path(root or os.environ.get(STORE_ENV) or "store").resolve()

    def path(self, kind: str, key: str) -> Path:
        """Where the result ``key`` of type ``kind`` lives."""
        return self.root / kind / key[:2] / f"{key}.nc"

    def _sidecar(self, kind: str, key: str) -> Path:
        return self.path(kind, key).with_suffix(".json")

    def has(self, kind: str, key: str) -> bool:
        """True when a complete, uncorrupted result is stored under ``key``."""
        return self._verified(kind, key)

    def _verified(self, kind: str, key: str) -> bool:
        data, sidecar = self.path(kind, key), self._sidecar(kind, key)
        if not (data.exists() and sidecar.exists()):
            return False
        try:
            expected = json.loads(sidecar.read_text())["sha256"]
        except (OSError, ValueError, KeyError):
            return False
        return _file_sha256(data) == expected

    def load(self, kind: str, key: str) -> xr.Dataset | None:
        """The stored Dataset (fully loaded into memory), or None if absent or corrupted.

        A corrupted or half-written entry is removed so that it is recomputed.
        """
        if not self._verified(kind, key):
            if self.path(kind, key).exists() or self._sidecar(kind, key).exists():
                log.warning("store entry %s/%s is incomplete or corrupted; it will be recomputed", kind, key)
                self.discard(kind, key)
            return None
        with xr.open_dataset(self.path(kind, key), engine="h5netcdf") as ds:
            return ds.load()

    def save(self, kind: str, key: str, dataset: xr.Dataset, meta: dict[str, Any] | None = None) -> Path:
        """Write ``dataset`` atomically under ``key``, then its checksum sidecar; return the data path."""
        path = self.path(kind, key)
        _write_atomically(path, lambda tmp: dataset.to_netcdf(tmp, engine="h5netcdf"))
        sidecar = json.dumps({"sha256": _file_sha256(path), "meta": meta or {}}, indent=1, default=str)
        _write_atomically(self._sidecar(kind, key), lambda tmp: tmp.write_text(sidecar))
        return path

    def discard(self, kind: str, key: str) -> None:
        """Remove the entry ``key`` (data and sidecar) if present."""
        self.path(kind, key).unlink(missing_ok=True)
        self._sidecar(kind, key).unlink(missing_ok=True)

    def get_or_compute(
        self,
        kind: str,
        key: str,
        compute: Callable[[], xr.Dataset],
        meta: dict[str, Any] | None = None,
    ) -> xr.Dataset:
        """The stored result under ``key``, computing and saving it first when missing or corrupted."""
        cached = self.load(kind, key)
        if cached is not None:
            return cached
        dataset = compute()
        self.save(kind, key, dataset, meta)
        return dataset
