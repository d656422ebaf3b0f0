"""The package finds a libLLVM >= 16 by itself and explains in one line when there is none."""

import subprocess
import sys

import pytest

from mspsf import backend


def test_find_llvm_picks_the_newest_version_at_least_16(tmp_path):
    for name in ["libLLVM-15.so", "libLLVM-16.so", "libLLVM.so.19.1", "libLLVM-14.so.1"]:
        (tmp_path / name).touch()
    assert backend.find_llvm((str(tmp_path),)) == str(tmp_path / "libLLVM.so.19.1")


def test_find_llvm_ignores_old_versions(tmp_path):
    (tmp_path / "libLLVM-15.so").touch()
    assert backend.find_llvm((str(tmp_path),)) is None


def test_backend_name_validates():
    assert backend.backend_name("CUDA") == "cuda"
    with pytest.raises(ValueError, match="backend = 'metal'"):
        backend.backend_name("metal")


def test_missing_llvm_gives_one_line_error(tmp_path):
    script = (
        "import os, mspsf.backend as b\n"
        f"os.environ[b.LLVM_ENV] = {str(tmp_path / 'libLLVM-15.so')!r}\n"
        "open(os.environ[b.LLVM_ENV], 'w').close()\n"
        "try:\n    b.require_backend('llvm')\n"
        "except b.BackendUnavailable as e:\n    print(str(e))\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    assert out.count("\n") == 1 and "LLVM >= 16" in out


def test_cli_reports_missing_llvm_without_crash(tmp_path):
    env_script = (
        "import os, sys\n"
        "os.environ['DRJIT_LIBLLVM_PATH'] = '/nonexistent/libLLVM-19.so'\n"
        "from mspsf.cli import main\n"
        "sys.exit(main(['mc', '--scattering', '0.1', '--photons', '100', '--out', "
        f"{str(tmp_path / 'x.nc')!r}]))\n"
    )
    proc = subprocess.run([sys.executable, "-c", env_script], capture_output=True, text=True)
    assert proc.returncode == 3
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert "DRJIT_LIBLLVM_PATH=/nonexistent/libLLVM-19.so does not exist" in proc.stderr
    assert "or set DRJIT_LIBLLVM_PATH" not in proc.stderr  # the user did: say what is wrong with it
    assert "Traceback" not in proc.stderr
