"""Choosing and preparing the Dr.Jit backend.

Dr.Jit's LLVM backend needs libLLVM >= 16: with Debian 12's LLVM 15 it crashes inside code
generation ("Cannot select: fminimum"). :func:`configure_llvm` therefore points
``DRJIT_LIBLLVM_PATH`` at the newest ``libLLVM`` >= 16 it finds, unless the user already set it.
It runs when :mod:`mspsf` is imported, i.e. before anything imports Dr.Jit. This module itself
never imports Dr.Jit, so the closed-form model stays usable on machines without it.
"""

from __future__ import annotations

import glob
import os
import re

MIN_LLVM_VERSION = 16
LLVM_ENV = "DRJIT_LIBLLVM_PATH"
BACKEND_ENV = "MSPSF_BACKEND"
SEARCH_DIRS = (
    "/usr/lib/x86_64-linux-gnu",
    "/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
    "/usr/lib64",
    "/usr/lib",
    "/usr/local/lib",
    "/opt/homebrew/opt/llvm/lib",
    "/usr/local/opt/llvm/lib",
)
_VERSION_PATTERN = re.compile(r"libLLVM[-.](?:so\.)?(\d+)")


class BackendUnavailable(RuntimeError):
    """No usable Dr.Jit backend: the message is one line saying what to install."""


def _llvm_version(path: str) -> int | None:
    match = _VERSION_PATTERN.search(os.path.basename(path))
    return int(match.group(1)) if match else None


def find_llvm(search_dirs: tuple[str, ...] = SEARCH_DIRS) -> str | None:
    """Return the path of the newest ``libLLVM`` with major version >= 16, or None.

    >>> path = find_llvm()  # e.g. '/usr/lib/x86_64-linux-gnu/libLLVM-19.so'
    """
    candidates = []
    for directory in search_dirs:
        for path in glob.glob(os.path.join(directory, "libLLVM*.so*")) + glob.glob(
            os.path.join(directory, "libLLVM*.dylib")
        ):
            version = _llvm_version(path)
            if version is not None and version >= MIN_LLVM_VERSION:
                candidates.append((version, path))
    return max(candidates)[1] if candidates else None


def configure_llvm() -> str | None:
    """Set ``DRJIT_LIBLLVM_PATH`` to a libLLVM >= 16 unless the user set it; return the path used."""
    if os.environ.get(LLVM_ENV):
        return os.environ[LLVM_ENV]
    path = find_llvm()
    if path is not None:
        os.environ[LLVM_ENV] = path
    return path


def backend_name(requested: str | None = None) -> str:
    """The backend to use: ``requested``, else ``$MSPSF_BACKEND``, else ``"llvm"``."""
    name = (requested or os.environ.get(BACKEND_ENV) or "llvm").lower()
    if name not in ("llvm", "cuda"):
        raise ValueError(f"backend = {name!r} is not valid; expected 'llvm' or 'cuda'")
    return name


def require_backend(requested: str | None = None) -> str:
    """Check that the chosen backend can run; raise :class:`BackendUnavailable` with one line if not.

    Returns the backend name (``"llvm"`` or ``"cuda"``). Imports Dr.Jit.
    """
    name = backend_name(requested)
    if name == "llvm":
        path = os.environ.get(LLVM_ENV)
        version = _llvm_version(path) if path else None
        if path is not None and not os.path.exists(path):  # only a user's setting can be missing
            raise BackendUnavailable(
                f"{LLVM_ENV}={path} does not exist; point it at a libLLVM >= {MIN_LLVM_VERSION} "
                "or unset it to let mspsf look for one"
            )
        if path is None:
            raise BackendUnavailable(
                f"no libLLVM >= {MIN_LLVM_VERSION} found for Dr.Jit's LLVM backend; install one "
                f"(Debian/Ubuntu: apt-get install libllvm19) or set {LLVM_ENV}"
            )
        if version is not None and version < MIN_LLVM_VERSION:
            raise BackendUnavailable(
                f"{LLVM_ENV}={path} is LLVM {version}, which crashes Dr.Jit; "
                f"LLVM >= {MIN_LLVM_VERSION} is needed (apt-get install libllvm19)"
            )
    import drjit as dr

    available = dr.has_backend(dr.JitBackend.LLVM if name == "llvm" else dr.JitBackend.CUDA)
    if not available:
        raise BackendUnavailable(f"Dr.Jit cannot start its {name.upper()} backend on this machine")
    return name
