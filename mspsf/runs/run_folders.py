"""Report folders with names no two runs share, even runs started in the same second."""

from __future__ import annotations

import time
from pathlib import Path


def claim_run_folder(reports: Path, settings_key: str) -> Path:
    """Create and return a new folder ``reports / RUN_ID``, e.g. ``20261220-113000-441a6f3a`` (local
    start time, ``settings_key``); an exclusive ``mkdir`` adds ``-2``, ``-3``, ... until a name is free."""
    stem = f"{time.strftime('%Y%m%d-%H%M%S')}-{settings_key}"
    reports.mkdir(parents=True, exist_ok=True)
    folder, suffix = reports / stem, 1
    while True:
        try:
            folder.mkdir()
        except FileExistsError:
            suffix += 1
            folder = reports / f"{stem}-{suffix}"
        else:
            return folder
