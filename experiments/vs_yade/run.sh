#!/usr/bin/env bash
# grainfit against YADE, side by side on this machine (issue 5). One command:
#   experiments/vs_yade/run.sh [--n 1000 --seeds 3 --inertia 1e-3 --jobs 2 --bench-n 1000,2000,10000]
# Installs YADE (Debian package yade, 2023.02a) if it is missing, builds grainfit if needed,
# runs the scenes in both codes and the step benchmark, and writes results/report.md.
# Not part of the build, the tests or CI.
set -euo pipefail
cd "$(dirname "$0")/../.."
if ! command -v yade >/dev/null; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends yade
fi
[ -x build/core/dem ] && [ -x build/experiments/bench_step ] || bash scripts/build.sh
exec /usr/bin/python3 experiments/vs_yade/compare.py "$@"
