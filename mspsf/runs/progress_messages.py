"""Log messages printed above tqdm progress bars instead of glued to a bar's line."""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from tqdm.contrib.logging import logging_redirect_tqdm


@contextmanager
def messages_above_bars() -> Iterator[None]:
    """While the block runs, log messages print on their own line above the tqdm bars (``tqdm.write``)."""
    root = logging.getLogger()
    fallback = None
    if not root.handlers:
        fallback = logging.StreamHandler(sys.stderr)
        fallback.setLevel(logging.WARNING)
        root.addHandler(fallback)
    try:
        with logging_redirect_tqdm():
            yield
    finally:
        if fallback is not None:
            root.removeHandler(fallback)
