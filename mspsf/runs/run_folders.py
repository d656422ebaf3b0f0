"""Report folders with names no two runs share, even runs started in the same second."""

from __future__ import annotations

import time
from pathlib import Path


def claim_run_folder(reports: Path, settings_key: str) -> Path:
    """Create and return a new folder ``reports / RUN_ID``; its name is the run's id.

    The id is the local start time to the second, then ``settings_key`` (e.g. 8 hex digits of the
    settings' content key), e.g. ``20261220-113000-441a6f3a``. The folder is made with an exclusive
    ``mkdir``, so when another run (any process) already took that name, ``-2``, ``-3``, ... is
    appended until a name is free: two runs never share a folder.
    """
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
