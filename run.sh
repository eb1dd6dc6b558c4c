#!/usr/bin/env bash
# Set up foldmesh in ./.venv (and the system library Open3D needs), then run
#   ./run.sh demo [foldmesh demo options]   mesh the embedded demo into out/demo/
#   ./run.sh test [pytest options]          run the test suite
#   ./run.sh bench                          run the benchmarks
#   ./run.sh fuzz [--cases N]               run the fuzz campaign (outcomes per family)
#   ./run.sh setup                          only set up
set -euo pipefail
cd "$(dirname "$0")"

PYTHON=${PYTHON:-python3}
VENV=.venv

need_python() {
  if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    echo "foldmesh needs Python >= 3.11 (found: $("$PYTHON" --version 2>&1)); set PYTHON=/path/to/python3.11" >&2
    exit 1
  fi
}

need_libusb() {
  # Open3D's Python module links against libusb-1.0 and fails to import without it.
  if ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then return; fi
  local install="apt-get install -y libusb-1.0-0"
  if command -v apt-get >/dev/null; then
    if [ "$(id -u)" = 0 ]; then
      echo "installing libusb-1.0 (needed by Open3D) ..." >&2
      (apt-get update -qq && DEBIAN_FRONTEND=noninteractive $install -qq) >&2 && return
    elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
      (sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive $install -qq) >&2 && return
    fi
  fi
  echo "Open3D needs the system library libusb-1.0 and it could not be installed automatically." >&2
  echo "Install it and run again: on Debian/Ubuntu 'sudo $install', on Fedora 'sudo dnf install libusb1'." >&2
  exit 1
}

need_chromium() {
  # The report test opens report.html in headless Chromium (tests only; the demo does not need it).
  if command -v chromium >/dev/null || command -v chromium-browser >/dev/null; then return; fi
  local install="apt-get install -y chromium"
  if command -v apt-get >/dev/null; then
    if [ "$(id -u)" = 0 ]; then
      echo "installing chromium (for the HTML report test) ..." >&2
      (apt-get update -qq && DEBIAN_FRONTEND=noninteractive $install -qq) >&2 && return
    elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
      (sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive $install -qq) >&2 && return
    fi
  fi
  echo "chromium could not be installed automatically; the HTML report test will be skipped" >&2
  echo "(install it with 'sudo $install' to run it; under CI=true that test fails instead)." >&2
}

need_gmsh_libs() {
  # The gmsh wheel (the Gmsh export test reads mesh.msh with it) links X11/GL libraries a server may lack.
  local missing=""
  for lib in libGLU.so.1 libXcursor.so.1 libXft.so.2 libXinerama.so.1 libfontconfig.so.1 libGL.so.1; do
    ldconfig -p 2>/dev/null | grep -q "$lib" || missing=1
  done
  [ -z "$missing" ] && return
  local install="apt-get install -y libglu1-mesa libxcursor1 libxft2 libxinerama1 libfontconfig1 libgl1"
  if command -v apt-get >/dev/null; then
    if [ "$(id -u)" = 0 ]; then
      echo "installing the system libraries of the gmsh module (for the Gmsh export test) ..." >&2
      (apt-get update -qq && DEBIAN_FRONTEND=noninteractive $install -qq) >&2 && return
    elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
      (sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive $install -qq) >&2 && return
    fi
  fi
  echo "the gmsh module's system libraries could not be installed; the Gmsh read-back test will be skipped" >&2
  echo "(install them with 'sudo $install'; under CI=true that test fails instead)." >&2
}

setup() {
  need_python
  need_libusb
  if [ ! -x "$VENV/bin/python" ]; then
    echo "creating $VENV ..." >&2
    "$PYTHON" -m venv "$VENV"
  fi
  # Reinstall only when the project's requirements changed.
  local stamp="$VENV/.foldmesh-installed" want
  want=$(sha256sum pyproject.toml | cut -d' ' -f1)
  if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "installing foldmesh and its dependencies into $VENV (first run takes a few minutes) ..." >&2
    "$VENV/bin/python" -m pip install --quiet --upgrade pip >&2
    "$VENV/bin/python" -m pip install --quiet -e ".[test]" >&2
    # Compile the numba kernels once, into their on-disk cache: the first run is then as fast as the next ones.
    "$VENV/bin/python" -m foldmesh.geometry.warmup >&2
    echo "$want" > "$stamp"
  fi
}

command=${1:-help}
[ $# -gt 0 ] && shift
case "$command" in
  setup) setup ;;
  demo)  setup; exec "$VENV/bin/foldmesh" demo -o out/demo "$@" ;;
  test)  setup; need_chromium; need_gmsh_libs; exec "$VENV/bin/python" -m pytest "$@" ;;
  bench) setup; exec "$VENV/bin/python" benchmarks/run.py "$@" ;;
  fuzz)  setup; exec nice -n 10 "$VENV/bin/python" benchmarks/fuzz.py "$@" ;;
  *) echo "usage: ./run.sh {demo|test|bench|fuzz|setup} [options]" >&2; exit 2 ;;
esac
