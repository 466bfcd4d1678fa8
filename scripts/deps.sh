#!/usr/bin/env bash
# Installs grainfit's build and run dependencies from Debian packages (idempotent: only what is
# missing is installed). Called by scripts/test.sh and scripts/calibrate-example.sh.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libnlopt-cxx-dev libceres-dev nlohmann-json3-dev libhdf5-dev libcli11-dev
  libgtest-dev libpng-dev zlib1g-dev libcairo2-dev fonts-dejavu-core
  clang libclang-rt-dev libomp-dev
  python3-matplotlib python3-h5py python3-numpy
  openmpi-bin libopenmpi-dev
  pybind11-dev python3-pybind11 python3-pytest
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
