"""Checks of command-line input made before any work: paths that must be readable or writable, counts.

Each check raises ValueError naming the option (``--out``), the value and what is valid; the
``mspsf`` command prints it as one line and exits with status 2. Writability is tested by doing it
(creating the folder and a temporary file in it), which also holds for root, for whom permission bits
do not count.
"""

from __future__ import annotations

import math
import os
import socket
import tempfile
import urllib.parse
from pathlib import Path

import numpy as np

MAX_PHOTONS = 10**12
"""The most photons one command accepts: about 9 days of the Dr.Jit engine on 2 cores."""
NPY_MAGIC = b"\x93NUMPY"
"""The first bytes of every ``.npy`` file (NumPy's format specification)."""
MAX_SEED = 2**62
"""Seeds of derived runs (offsets, batch indices) stay below the engine's 2**63."""


def _reason(error: OSError) -> str:
    return error.strerror or str(error)


def writable_folder(path: str | os.PathLike[str], option: str) -> Path:
    """Create the folder ``path`` (with its parents) and check that a file can be written in it."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{option} {str(folder)!r} is a file, not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        reason = _reason(error)
        raise ValueError(f"{option} {str(folder)!r} cannot be created as a folder ({reason})") from None
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise ValueError(
            f"{option} {str(folder)!r} is a folder no file can be written in ({_reason(error)}); "
            "give a folder you can write to"
        ) from None
    return folder


def writable_file(path: str | os.PathLike[str], option: str) -> Path:
    """Check that the file ``path`` can be written (its folder is created); an existing folder is refused."""
    file = Path(path)
    if str(path) == "":
        raise ValueError(f"{option} '' is empty; give the path of a file to write")
    if file.is_dir():
        raise ValueError(
            f"{option} {str(path)!r} is an existing folder; give the path of a file to write "
            f"(e.g. {str(file / 'NAME')!r})"
        )
    writable_folder(file.parent, f"{option} {str(file)!r}: its folder")
    if file.exists() and not os.access(file, os.W_OK):
        raise ValueError(f"{option} {str(file)!r} exists and cannot be overwritten")
    return file


def readable_file(path: str | os.PathLike[str], option: str) -> Path:
    """Check that ``path`` is an existing file that can be opened for reading."""
    file = Path(path)
    if not file.exists():
        raise ValueError(f"{option} {str(file)!r} does not exist")
    if not file.is_file():
        raise ValueError(f"{option} {str(file)!r} is not a file")
    try:
        with open(file, "rb"):
            pass
    except OSError as error:
        raise ValueError(f"{option} {str(file)!r} cannot be read ({_reason(error)})") from None
    return file


def density_array(path: str | os.PathLike[str], option: str = "--density") -> np.ndarray:
    """The array of a ``.npy`` file (no pickles); ValueError naming ``option`` when it is not one."""
    file = readable_file(path, option)
    with open(file, "rb") as stream:
        if stream.read(len(NPY_MAGIC)) != NPY_MAGIC:
            raise ValueError(
                f"{option} {str(file)!r} is not a .npy array file (no .npy header; write one with numpy.save)"
            )
    try:
        return np.load(file, allow_pickle=False)
    except (ValueError, OSError, EOFError) as error:
        raise ValueError(f"{option} {str(file)!r} is not a .npy array file ({error})") from None


def store_folder(path: str | os.PathLike[str] | None) -> Path:
    """The result cache folder (``--store``, else ``$MSPSF_STORE``, else ``./store``), checked writable."""
    from mspsf.store import STORE_ENV, Store

    option = "--store" if path else (STORE_ENV if os.environ.get(STORE_ENV) else "--store (default ./store)")
    return writable_folder(Store(path).root, option)


def count(value: float, option: str, low: int = 1, high: int = MAX_PHOTONS) -> int:
    """``value`` (e.g. ``1e6`` from the command line) as an integer in ``[low, high]``."""
    valid = f"an integer {low:,} to {high:.3g}" if high >= 10**6 else f"an integer {low} to {high}"
    if not (math.isfinite(value) and value == math.floor(value) and low <= value <= high):
        raise ValueError(f"{option} = {value!r} is not valid; valid: {valid}")
    return int(value)


def seed(value: int, option: str = "--seed") -> int:
    """A base seed in ``[0, MAX_SEED)``."""
    if not 0 <= value < MAX_SEED:
        raise ValueError(f"{option} = {value!r} is not valid; valid: an integer 0 to 2**62 - 1")
    return value


def max_angle(value: float, option: str = "--max-angle") -> float | None:
    """The slice direction filter in degrees: 0 means none, else ``0 < value <= 180``."""
    if value == 0:
        return None
    if not (math.isfinite(value) and 0 < value <= 180):
        raise ValueError(
            f"{option} = {value!r} degrees is not valid; valid: 0 (no filter) or 0 < angle <= 180"
        )
    return value


def scheduler(address: str, timeout: float = 5.0) -> None:
    """ValueError naming ``--scheduler`` when nothing listens at a ``tcp://HOST:PORT`` address."""
    parsed = urllib.parse.urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = parsed.hostname, parsed.port
    except ValueError:
        host = port = None
    if parsed.scheme != "tcp" or not host or port is None:
        raise ValueError(f"--scheduler = {address!r} is not valid; valid: tcp://HOST:PORT")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as error:
        raise ValueError(f"--scheduler {address}: no Dask scheduler reachable ({error})") from None
