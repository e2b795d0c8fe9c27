#!/usr/bin/env bash
# Installs the Debian packages teamgrasp builds against. Idempotent: when every
# package is already present it changes nothing and makes no network request.
# Run as root (or with sudo available).
# Usage: scripts/install-deps.sh [--bench] [--mpi]   (--bench adds minizinc and
# rsvg-convert for teamgrasp-bench's csp comparison and PNG charts; --mpi adds
# Open MPI, for teamgrasp-precompute-mpi, which the build makes when MPI is found)
# The viewer page bundles three.js with npm at build time (viewer/README.md):
# nodejs and npm are installed when the `npm` command is absent (nodejs only
# when there is no `node` either, so a node from elsewhere is kept).
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config
  libeigen3-dev libembree-dev liboctomap-dev libtbb-dev libceres-dev
  liburdfdom-dev liburdfdom-headers-dev libtinyxml-dev libassimp-dev
  libxxhash-dev
  nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  liborocos-kdl-dev libkdl-parser-dev libfcl-dev libqhull-dev libompl-dev
  libpng-dev libfreetype-dev fonts-dejavu-core
  python3 python3-dev pybind11-dev python3-pytest python3-numpy
)
for arg in "$@"; do
  case "$arg" in
    --bench) packages+=(minizinc librsvg2-bin time) ;;
    --mpi) packages+=(libopenmpi-dev openmpi-bin) ;;
    *) echo "install-deps: unknown option $arg (use --bench, --mpi)" >&2; exit 2 ;;
  esac
done

missing=()
if ! command -v npm >/dev/null 2>&1; then
  command -v node >/dev/null 2>&1 || missing+=(nodejs)
  missing+=(npm)
fi
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}" >&2
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: missing packages (${missing[*]}) and not root; run as root" >&2
    exit 2
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
