"""Log messages printed above tqdm progress bars instead of glued to a bar's line."""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterator
from contextlib import contextmanager

from tqdm.contrib.logging import logging_redirect_tqdm


@contextmanager
def messages_above_bars() -> Iterator[None]:
    """While the block runs, log messages reach the console through ``tqdm.write``: the bars on
    stderr are cleared, the message printed on its own line, the bars drawn again.

    The root logger's console handlers are redirected (tqdm's ``logging_redirect_tqdm``); with no
    handler configured at all (the ``mspsf`` command), the one Python would fall back to (warnings and
    worse to stderr) is put in place for the time of the block, redirected the same way.
    """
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
