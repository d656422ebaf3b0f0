"""bootstrap.sh: the libLLVM test under `set -euo pipefail`, and no apt-get when everything is present.

The script is sourced in a bash subshell (sourcing defines its functions and runs nothing else).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from mspsf.backend import find_llvm

BOOTSTRAP = Path(__file__).resolve().parents[1] / "bootstrap.sh"
pytestmark = pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")


def _bash(script: str, cwd: Path, path_prefix: Path | None = None) -> subprocess.CompletedProcess:
    prefix = f'export PATH="{path_prefix}:$PATH"; ' if path_prefix else ""
    command = f"set -euo pipefail; {prefix}source {BOOTSTRAP}; {script}"
    return subprocess.run(["bash", "-c", command], cwd=cwd, capture_output=True, text=True, timeout=60)


def test_have_llvm16_reads_versions_and_skips_unmatched_globs(tmp_path):
    old, new, empty = tmp_path / "old", tmp_path / "new", tmp_path / "empty"
    for folder in (old, new, empty):
        folder.mkdir()
    (old / "libLLVM-15.so.1").touch()
    (new / "libLLVM.so.19.1").touch()
    assert _bash(f"have_llvm16 {old} {empty} /nonexistent", tmp_path).returncode == 1
    # before the fix, `ls` of a glob matching nothing failed the pipeline under pipefail
    assert _bash(f"have_llvm16 {empty} /nonexistent {new}", tmp_path).returncode == 0
    system = _bash("have_llvm16", tmp_path).returncode
    assert system == (0 if find_llvm() is not None else 1)


def _apt_stub(tmp_path: Path) -> tuple[Path, Path]:
    """A folder with `apt-get` and `sudo` stubs that log their calls, and the log."""
    stubs, log = tmp_path / "stubs", tmp_path / "apt.log"
    stubs.mkdir()
    for name in ("apt-get", "sudo"):
        stub = stubs / name
        stub.write_text(
            f'#!/usr/bin/env bash\necho "{name} $*" >> {log}\n' + ('"$@"\n' if name == "sudo" else "")
        )
        stub.chmod(0o755)
    return stubs, log


@pytest.mark.skipif(find_llvm() is None, reason="needs an installed libLLVM >= 16")
def test_no_apt_get_when_everything_is_present(tmp_path):
    venv_python = tmp_path / ".venv" / "bin" / "python"
    venv_python.parent.mkdir(parents=True)
    venv_python.write_text("#!/bin/sh\n")
    venv_python.chmod(0o755)
    stubs, log = _apt_stub(tmp_path)
    result = _bash("install_system_packages", tmp_path, stubs)
    assert result.returncode == 0, result.stderr
    assert not log.exists(), log.read_text()
    # the same with libLLVM missing does call apt-get (the stub): the check above can fail
    result = _bash("have_llvm16() { return 1; }; install_system_packages", tmp_path, stubs)
    assert result.returncode == 0, result.stderr
    assert "apt-get install -y -qq libllvm19" in log.read_text()


def test_the_tests_browser_is_installed_only_where_missing(tmp_path):
    """``bootstrap.sh test`` installs chromium (the first-screen test's browser) where it is absent, and
    calls no apt-get where a ``chromium`` is on the PATH."""
    stubs, log = _apt_stub(tmp_path)
    (stubs / "chromium").write_text("#!/bin/sh\n")
    (stubs / "chromium").chmod(0o755)
    assert _bash("install_test_packages", tmp_path, stubs).returncode == 0
    assert not log.exists()
    result = _bash("command() { return 1; }; install_test_packages", tmp_path, stubs)
    assert result.returncode == 0, result.stderr
    assert "apt-get install -y -qq chromium" in log.read_text()


def _python_stub(tmp_path: Path, uv: str) -> Path:
    """A ``.venv/bin/python`` stub that logs its calls. ``pip install uv`` fails when ``uv`` is
    ``"missing"`` (no wheel, no index), else puts a logging ``uv`` stub beside it, one that exits 1 when
    ``uv`` is ``"failing"`` (an index only pip is configured for)."""
    bin_dir, log = tmp_path / ".venv" / "bin", tmp_path / "install.log"
    bin_dir.mkdir(parents=True)
    uv_path = bin_dir / "uv"
    status = 1 if uv == "failing" else 0
    make_uv = (
        f"printf '#!/bin/sh\\necho \"uv $*\" >> {log}\\nexit {status}\\n' > {uv_path}; "
        f"chmod +x {uv_path}; exit 0"
    )
    python = bin_dir / "python"
    python.write_text(
        f'#!/usr/bin/env bash\necho "python $*" >> {log}\n'
        f'if [ "$*" = "-m pip install -q uv" ]; then {"exit 1" if uv == "missing" else make_uv}; fi\n'
    )
    python.chmod(0o755)
    return log


@pytest.mark.parametrize(
    ("uv", "tried"), [("works", ["uv"]), ("missing", ["pip"]), ("failing", ["uv", "pip"])]
)
def test_python_packages_install_with_uv_else_pip(tmp_path, uv, tried):
    """uv installs the package where it can be installed and works; pip does where it cannot be
    installed, and after it where it fails."""
    log = _python_stub(tmp_path, uv)
    result = _bash("install_python_packages", tmp_path)
    assert result.returncode == 0, result.stderr
    commands = {
        "uv": "uv pip install -q --python .venv/bin/python -e .[test]",
        "pip": "python -m pip install -q -e .[test]",
    }
    calls = [line for line in log.read_text().splitlines() if line in commands.values()]
    assert calls == [commands[name] for name in tried], calls


def test_a_wrong_mode_is_refused_before_anything_is_installed(tmp_path):
    """``bash bootstrap.sh tests`` (for ``test``) says its usage and exits 2 at once: no apt-get, no venv.
    Before, it installed everything first and said the usage only then."""
    stubs, log = _apt_stub(tmp_path)
    copy = tmp_path / "bootstrap.sh"
    copy.write_text(BOOTSTRAP.read_text())
    env_path = f"{stubs}:/usr/bin:/bin"
    result = subprocess.run(
        ["bash", str(copy), "tests"], capture_output=True, text=True, timeout=60, env={"PATH": env_path}
    )
    assert result.returncode == 2, result.stderr
    assert "usage: bash bootstrap.sh run|test" in result.stderr and "'tests'" in result.stderr
    assert not log.exists() and not (tmp_path / ".venv").exists()
