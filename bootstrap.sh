#!/usr/bin/env bash
# Set up mspsf on a fresh Debian/Ubuntu machine, then run the main job or the tests.
#   bash bootstrap.sh run    install everything, then run `mspsf validate` (the quick default)
#   bash bootstrap.sh test   install everything, then run ruff and the fast test tier
# Needs root or sudo for the system packages (python3-venv, libllvm19 when no libLLVM >= 16 exists).
set -euo pipefail
cd "$(dirname "$0")"
mode="${1:-run}"

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

have_llvm16() {
  ls /usr/lib/*/libLLVM*.so* /lib/*/libLLVM*.so* /usr/lib/libLLVM*.so* 2>/dev/null \
    | grep -Eo 'libLLVM[-.](so\.)?[0-9]+' | grep -Eo '[0-9]+$' | awk '$1 >= 16 {found=1} END {exit !found}'
}

apt_updated=0
apt_install() {
  if [ "$apt_updated" -eq 0 ]; then as_root apt-get update -qq; apt_updated=1; fi
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "$@" >/dev/null
}

if ! have_llvm16; then
  echo "bootstrap: installing libllvm19 (Dr.Jit's LLVM backend needs LLVM >= 16)"
  apt_install libllvm19
fi
if [ ! -x .venv/bin/python ]; then
  if ! python3 -m venv --help >/dev/null 2>&1 || ! python3 -c 'import ensurepip' 2>/dev/null; then
    echo "bootstrap: installing python3-venv"
    apt_install python3-venv python3-pip
  fi
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e '.[test]'

case "$mode" in
  run)  shift || true; exec .venv/bin/mspsf validate "$@" ;;
  test) shift || true
        .venv/bin/ruff check .
        exec .venv/bin/python -m pytest "$@" ;;
  *) echo "usage: bash bootstrap.sh run|test [args...]" >&2; exit 2 ;;
esac
