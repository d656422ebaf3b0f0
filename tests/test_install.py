"""A regular (non-editable) `pip install .` into a fresh venv ships the reference tolerances and checks them.

Slow: builds the package from a copy of the tracked files and installs it with its dependencies (from
pip's cache or index) into a new virtual environment, then runs the command from a folder outside the
repository, where no `reference.toml` lies around.
"""

from __future__ import annotations

import shutil
import subprocess
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _run(args: list[str], cwd: Path, timeout: float = 900) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_regular_install_checks_the_shipped_tolerances(tmp_path):
    if shutil.which("git") is None or not (REPO / ".git").exists():
        pytest.skip("needs the git checkout to copy the tracked files")
    source = tmp_path / "source"
    files = _run(["git", "ls-files", "-z"], REPO).stdout.split("\0")
    for name in filter(None, files):
        if (REPO / name).is_file():
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, source / name)
    venv.create(tmp_path / "venv", with_pip=True)
    bin_dir = tmp_path / "venv" / "bin"
    install = _run([str(bin_dir / "python"), "-m", "pip", "install", "-q", str(source)], tmp_path)
    assert install.returncode == 0, install.stderr[-2000:]
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    mspsf = str(bin_dir / "mspsf")

    shipped = _run(
        [
            str(bin_dir / "python"),
            "-c",
            "from mspsf.runs.validation import REFERENCE_FILE as t; from mspsf.validate import "
            "load_reference_file; print(t); print(len(load_reference_file(t)))",
        ],
        outside,
    )
    path, count = shipped.stdout.split()
    assert "site-packages" in path and path.endswith("mspsf/data/reference.toml"), path
    assert int(count) >= 50
    assert _run([mspsf, "--version"], outside).stdout.startswith("mspsf 0.1.0")
    assert "--reference" in _run([mspsf, "validate", "--help"], outside).stdout

    # a tiny run against the shipped references: checked, and too small to resolve them, so it fails
    # naming the quantities it cannot resolve at 2e4 photons
    tiny = ["-q", "-n", "20000", "--batches", "3", "--reference-photons", "9000", "--side-view-photons"]
    tiny += ["20000", "--volpath-spp", "64", "-b", "0.2", "--store", "store", "--reports", "reports"]
    run = _run([mspsf, "validate", *tiny], outside)
    assert run.returncode == 1, run.stderr[-2000:]
    assert "site-packages" in run.stdout and "reference.toml" in run.stdout
    assert "UNRESOLVED" in run.stderr and "[b=0.2" in run.stderr and "at 2e+04 photons" in run.stderr
    assert "Traceback" not in run.stderr
    assert "nothing checked" not in run.stdout
