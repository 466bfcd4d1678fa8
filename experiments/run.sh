#!/usr/bin/env bash
# One command per experiment, e.g.
#   experiments/run.sh fig2 [--n 1000 --inertia 1e-3 --seeds 3 --jobs 2]
#   experiments/run.sh accuracy | timestep | optimisers | coverage [--seeds 6 --n 500]
# Builds if needed, then runs the study with Debian's Python (numpy, matplotlib, h5py).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/core/dem ] && [ -x build/experiments/bench_step ] || bash scripts/build.sh
study="${1:-}"
case "$study" in
  accuracy) shift; exec /usr/bin/python3 experiments/accuracy_study.py "$@" ;;
  timestep) shift; exec /usr/bin/python3 experiments/timestep_study.py "$@" ;;
  optimisers) shift; exec /usr/bin/python3 experiments/optimiser_study.py "$@" ;;
  coverage) shift; [ -x build/experiments/coverage_study ] || bash scripts/build.sh; exec build/experiments/coverage_study "$@" ;;
  *) exec /usr/bin/python3 experiments/studies.py "$@" ;;
esac
