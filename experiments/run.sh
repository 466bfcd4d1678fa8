#!/usr/bin/env bash
# One command per experiment: experiments/run.sh fig2 [--n 1000 --inertia 1e-3 --seeds 3 --jobs 2]
# Builds if needed, then runs the study with Debian's Python (numpy, matplotlib, h5py).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/core/dem ] || bash scripts/build.sh
exec /usr/bin/python3 experiments/studies.py "$@"
