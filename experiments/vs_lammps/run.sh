#!/usr/bin/env bash
# grainfit against LAMMPS (Debian package lammps, 2022-01-06) on the same packings (issue 12).
#   experiments/vs_lammps/run.sh [--n 2000,10000] [--steps 500] [--repeats 5] [--results DIR] [--yade no]
# Installs LAMMPS and YADE (Debian packages lammps, yade; ~1 GB for YADE) if they are missing,
# builds grainfit's bench_step twice (native, -march=native, in build/; portable,
# GRAINFIT_NATIVE=OFF, in build-portable/) if needed, then, one code after the other on one
# pinned core: grainfit native (and it exports the packings), grainfit portable, LAMMPS and YADE
# on the exported packings. With --yade no, YADE is neither installed nor run, and its figures
# come from experiments/vs_yade/results/bench.csv (an earlier run, labelled so).
# Writes results/bench.csv and results/report.md. Not part of the build, the tests or CI.
# BUILD=dir and BUILD_PORTABLE=dir choose other build folders.
set -euo pipefail
cd "$(dirname "$0")/../.."
want_yade=1
prev=""
for arg in "$@"; do
  { [ "$prev" = "--yade" ] && [ "$arg" = "no" ]; } || [ "$arg" = "--yade=no" ] && want_yade=0
  prev=$arg
done
missing=()
command -v lmp >/dev/null || missing+=(lammps)
[ "$want_yade" = 1 ] && ! command -v yade >/dev/null && missing+=(yade)
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends "${missing[@]}"
fi
BUILD=${BUILD:-build}
BUILD_PORTABLE=${BUILD_PORTABLE:-build-portable}
if [ ! -x "$BUILD/experiments/bench_step" ]; then
  cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release && cmake --build "$BUILD" --target bench_step
fi
if [ ! -x "$BUILD_PORTABLE/experiments/bench_step" ]; then
  cmake -S . -B "$BUILD_PORTABLE" -G Ninja -DCMAKE_BUILD_TYPE=Release -DGRAINFIT_NATIVE=OFF -DGRAINFIT_BUILD_TESTS=OFF
  cmake --build "$BUILD_PORTABLE" --target bench_step
fi
exec /usr/bin/python3 experiments/vs_lammps/compare.py --native "$BUILD/experiments/bench_step" \
  --portable "$BUILD_PORTABLE/experiments/bench_step" "$@"
