#!/usr/bin/env bash
# Set up mspsf on a fresh Debian/Ubuntu machine, then run the main job or the tests.
#   bash bootstrap.sh run    install everything, then run `mspsf validate` (the quick default)
#   bash bootstrap.sh test   install everything, then run ruff and the fast test tier
# Needs root or sudo for the system packages (python3-venv, libllvm19 when no libLLVM >= 16 exists;
# for the tests chromium).
set -euo pipefail

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

# True when a libLLVM >= 16 is installed, looked for in the folders given (default: the system's).
# A glob that matches nothing is skipped (nullglob), so one missing pattern cannot fail the test.
have_llvm16() (
  shopt -s nullglob
  local dirs=("$@") lib version
  [ "${#dirs[@]}" -gt 0 ] || dirs=(/usr/lib/* /lib/* /usr/lib /usr/lib/llvm-*/lib)
  for dir in "${dirs[@]}"; do
    for lib in "$dir"/libLLVM*.so*; do
      version=$(basename "$lib" | grep -Eo '^libLLVM[-.](so\.)?[0-9]+' | grep -Eo '[0-9]+$') || continue
      [ "$version" -ge 16 ] && return 0
    done
  done
  return 1
)

apt_updated=0
apt_install() {
  if [ "$apt_updated" -eq 0 ]; then as_root apt-get update -qq; apt_updated=1; fi
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "$@" >/dev/null
}

# The system packages, each only where it is missing: no apt-get at all when everything is present.
install_system_packages() {
  if ! have_llvm16; then
    echo "bootstrap: installing libllvm19 (Dr.Jit's LLVM backend needs LLVM >= 16)"
    apt_install libllvm19
  fi
  if [ ! -x .venv/bin/python ] && { ! python3 -m venv --help >/dev/null 2>&1 || ! python3 -c 'import ensurepip' 2>/dev/null; }; then
    echo "bootstrap: installing python3-venv"
    apt_install python3-venv python3-pip
  fi
}

# The packages only the tests need: Debian's chromium (the report's first screen is checked in a real
# headless browser), only where it is missing.
install_test_packages() {
  if ! command -v chromium >/dev/null 2>&1; then
    echo "bootstrap: installing chromium (the tests open the report in a headless browser)"
    apt_install chromium
  fi
}

# The Python packages into .venv: uv resolves and installs the same versions as pip from PyPI, about
# ten times faster (a fresh venv, 2026-12-25: pip 38.7 s with its cache warm, uv 3.9 s with its cache
# cold; uv compiles no bytecode, Python does at the first import). pip where uv cannot be installed or
# fails (uv reads neither pip.conf nor PIP_* settings: a mirror or certificate only pip knows).
install_python_packages() {
  if .venv/bin/python -m pip install -q uv >/dev/null 2>&1 && [ -x .venv/bin/uv ] \
    && .venv/bin/uv pip install -q --python .venv/bin/python -e '.[test]'; then
    return 0
  fi
  echo "bootstrap: uv not available or failed, installing with pip" >&2
  .venv/bin/python -m pip install -q -e '.[test]'
}

# Sourced (e.g. by the tests): define the functions only.
if [ "${BASH_SOURCE[0]}" != "$0" ]; then return 0; fi

cd "$(dirname "$0")"
mode="${1:-run}"
case "$mode" in  # a wrong word is said before anything is installed
  run|test) ;;
  *) echo "usage: bash bootstrap.sh run|test [args...] (got '$mode')" >&2; exit 2 ;;
esac
install_system_packages
[ -x .venv/bin/python ] || python3 -m venv .venv
install_python_packages

case "$mode" in
  run)  shift || true; exec .venv/bin/mspsf validate "$@" ;;
  test) shift || true
        install_test_packages
        .venv/bin/ruff check .
        exec .venv/bin/python -m pytest "$@" ;;
esac
