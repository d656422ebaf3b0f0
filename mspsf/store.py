"""A content-addressed cache of results on disk, safe to share between processes.

Each result is an xarray Dataset saved as NetCDF (classic netCDF3; HDF5 where that would change it)
under a key that is the SHA-256 of a canonical JSON description of what produced it (scene, photons,
seed, tallies, engine revision). Files are written atomically (temporary file, fsync, rename) and
listed with their own SHA-256 in a small JSON sidecar written after the data, so an interrupted write
or a corrupted file is detected on load and the result recomputed, never read as data.

Processes (and threads) that share a store claim an entry before they judge, write or compute it: an
exclusive ``flock`` on the entry's lock file ``<key>.lock``. A second process that needs an entry
being computed waits for it and loads the result instead of computing it again
(:meth:`Store.obtain`); :meth:`Store.busy` lets a caller do other work first. An entry is only called
corrupted, and removed, under its claim, so a write in progress elsewhere is never mistaken for a
corrupted file. A holder that dies releases its claim with its file descriptors (the kernel does it);
the lock file it leaves behind is taken and removed by the next holder. ``flock`` is Unix-only (Linux,
BSD); on NFS, Linux makes it a byte-range lock the server coordinates between machines, unless the
store is mounted ``nolock`` or ``local_lock=flock|all`` (claims then hold on one machine only).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import logging
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import Any

import numpy as np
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


_INT32 = np.iinfo(np.int32)


def _within_int32(array: np.ndarray) -> bool:
    return array.size == 0 or bool(_INT32.min <= array.min() and array.max() <= _INT32.max)


def _classic_attribute(value: Any) -> bool:
    """A string, a float64 or an int64 within 32 bits (scalar or array): what netCDF3 gives back."""
    if isinstance(value, str):
        return True
    if isinstance(value, bool | np.bool_):
        return False
    array = np.asarray(value)
    return array.dtype == np.float64 or (array.dtype == np.int64 and _within_int32(array))


def _classic(dataset: xr.Dataset) -> bool:
    """True when netCDF3 holds ``dataset`` exactly (with :func:`_read_netcdf`'s restoring): variables of
    float64, int64 within 32 bits, bool or strings, attributes as :func:`_classic_attribute`. Anything
    else (other integer widths, unsigned, float32, complex, times, string-list attributes) would come back
    changed or fail."""
    for variable in dataset.variables.values():
        dtype = variable.dtype
        fits = dtype in (np.float64, np.bool_) or dtype.kind in "UO"
        if not (fits or (dtype == np.int64 and _within_int32(variable.values))):
            return False
    items = (dataset, *dataset.variables.values())
    return all(_classic_attribute(value) for item in items for value in item.attrs.values())


def _write_netcdf(dataset: xr.Dataset, path: Path) -> None:
    """``dataset`` to ``path`` as classic netCDF3 where that holds it exactly (:func:`_classic`), else as
    HDF5. netCDF3 (scipy's writer) takes a fifth of HDF5's time per Monte Carlo batch (0.008 against
    0.042 s here; 219 files in an empty store's validation) and a seventh to read."""
    dataset.to_netcdf(path, engine="scipy" if _classic(dataset) else "h5netcdf")


def _read_netcdf(path: Path) -> xr.Dataset:
    """The Dataset of a file :func:`_write_netcdf` wrote (either format, found from its first bytes),
    loaded; from netCDF3, the dtypes HDF5 keeps restored: 32-bit integers (variables and attributes)
    widened back to the int64 written, strings from objects back to fixed width, native byte order."""
    with open(path, "rb") as handle:
        classic = handle.read(3) == b"CDF"
    with xr.open_dataset(path, engine="scipy" if classic else "h5netcdf") as ds:
        dataset = ds.load()
    if not classic:
        return dataset
    for item in (dataset, *dataset.variables.values()):
        for name, value in item.attrs.items():
            if isinstance(value, np.ndarray | np.number):
                item.attrs[name] = value.astype(_as_written(value.dtype))[()]
    for name, variable in list(dataset.variables.items()):
        if _as_written(variable.dtype) != variable.dtype:
            dataset[name] = variable.astype(_as_written(variable.dtype))
    return dataset


def _as_written(dtype: np.dtype) -> np.dtype:
    """The dtype written for netCDF3's ``dtype`` (:func:`_classic` lets no other integers through): a
    32-bit integer (either byte order) as int64, objects (strings) as fixed-width strings, big-endian as
    native."""
    if dtype.kind == "i" and dtype.itemsize == 4:
        return np.dtype(np.int64)
    if dtype.kind == "O":
        return np.dtype(str)
    return dtype.newbyteorder("=")


@contextmanager
def _exclusive(lock: Path, *, wait: bool = True) -> Iterator[bool]:
    """Hold an exclusive ``flock`` on the file ``lock`` while the block runs and yield True; with
    ``wait`` False, yield False at once (holding nothing) when someone else holds it.

    The holder removes the file before it lets go, so a waiter that then gets the lock of a file no
    longer at ``lock`` opens the path again. A lock file left by a holder that died is not held by
    anyone: the next caller takes it at once.
    """
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX if wait else fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            fd = -1
            break
        try:
            current = os.stat(lock)
        except FileNotFoundError:
            current = None
        opened = os.fstat(fd)
        if current is not None and (current.st_dev, current.st_ino) == (opened.st_dev, opened.st_ino):
            break
        os.close(fd)
    if fd < 0:
        yield False
        return
    try:
        yield True
    finally:
        lock.unlink(missing_ok=True)
        os.close(fd)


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

    def _claim(self, kind: str, key: str, *, wait: bool = True) -> AbstractContextManager[bool]:
        return _exclusive(self.path(kind, key).with_suffix(".lock"), wait=wait)

    def has(self, kind: str, key: str) -> bool:
        """True when a complete, uncorrupted result is stored under ``key``."""
        return self._verified(kind, key)

    def busy(self, kind: str, key: str) -> bool:
        """True when another process (or thread) holds the claim on ``key`` now, e.g. computing it."""
        with self._claim(kind, key, wait=False) as held:
            return not held

    def _verified(self, kind: str, key: str) -> bool:
        data, sidecar = self.path(kind, key), self._sidecar(kind, key)
        if not (data.exists() and sidecar.exists()):
            return False
        try:
            expected = json.loads(sidecar.read_text())["sha256"]
        except (OSError, ValueError, KeyError):
            return False
        try:
            return _file_sha256(data) == expected
        except FileNotFoundError:
            return False

    def _present(self, kind: str, key: str) -> bool:
        return self.path(kind, key).exists() or self._sidecar(kind, key).exists()

    def _read(self, kind: str, key: str) -> xr.Dataset | None:
        if not self._verified(kind, key):
            return None
        return _read_netcdf(self.path(kind, key))

    def _read_or_discard(self, kind: str, key: str) -> xr.Dataset | None:
        """Under the claim: the verified entry, or None after removing an incomplete or corrupted one."""
        dataset = self._read(kind, key)
        if dataset is None and self._present(kind, key):
            log.warning("store entry %s/%s is incomplete or corrupted; it will be recomputed", kind, key)
            self._remove(kind, key)
        return dataset

    def load(self, kind: str, key: str) -> xr.Dataset | None:
        """The stored Dataset (fully loaded into memory), or None if absent or corrupted.

        An entry that does not verify is judged again under its claim (a write in progress elsewhere
        finishes first); one that is still incomplete or corrupted is removed so that it is recomputed.
        """
        dataset = self._read(kind, key)
        if dataset is not None or not self._present(kind, key):
            return dataset
        with self._claim(kind, key):
            return self._read_or_discard(kind, key)

    def save(self, kind: str, key: str, dataset: xr.Dataset, meta: dict[str, Any] | None = None) -> Path:
        """Write ``dataset`` atomically under ``key``, then its checksum sidecar; return the data path."""
        with self._claim(kind, key):
            return self._write(kind, key, dataset, meta)

    def _write(self, kind: str, key: str, dataset: xr.Dataset, meta: dict[str, Any] | None) -> Path:
        path = self.path(kind, key)
        _write_atomically(path, lambda tmp: _write_netcdf(dataset, tmp))
        sidecar = json.dumps({"sha256": _file_sha256(path), "meta": meta or {}}, indent=1, default=str)
        _write_atomically(self._sidecar(kind, key), lambda tmp: tmp.write_text(sidecar))
        return path

    def discard(self, kind: str, key: str) -> None:
        """Remove the entry ``key`` (data and sidecar) if present."""
        with self._claim(kind, key):
            self._remove(kind, key)

    def _remove(self, kind: str, key: str) -> None:
        self.path(kind, key).unlink(missing_ok=True)
        self._sidecar(kind, key).unlink(missing_ok=True)

    def obtain(
        self,
        kind: str,
        key: str,
        compute: Callable[[], xr.Dataset],
        meta: dict[str, Any] | None = None,
    ) -> tuple[xr.Dataset, bool]:
        """The result under ``key`` and whether it was stored already (True) or computed now (False).

        Missing or corrupted, it is computed under the entry's claim and saved; a process that asks
        for it meanwhile waits, then loads it (True), so every entry is computed once however many
        processes share the store.
        """
        dataset = self._read(kind, key)
        if dataset is not None:
            return dataset, True
        with self._claim(kind, key):
            dataset = self._read_or_discard(kind, key)
            if dataset is not None:
                return dataset, True
            dataset = compute()
            self._write(kind, key, dataset, meta)
            return dataset, False

    def get_or_compute(
        self,
        kind: str,
        key: str,
        compute: Callable[[], xr.Dataset],
        meta: dict[str, Any] | None = None,
    ) -> xr.Dataset:
        """The stored result under ``key``, computing and saving it first when missing or corrupted
        (:meth:`obtain` without the flag)."""
        return self.obtain(kind, key, compute, meta)[0]
