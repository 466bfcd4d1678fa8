#!/usr/bin/env bash
# One command per experiment, e.g.
#   experiments/run.sh fig2 [--n 1000 --inertia 1e-3 --seeds 3 --jobs 2]
#   experiments/run.sh accuracy | fidelity | timestep | optimisers | coverage [--seeds 6 --n 500]
# Builds if needed, then runs the study with Debian's Python (numpy, matplotlib, h5py).
# Under an MPI launcher (mpirun -np K experiments/run.sh coverage | timestep | optimisers ...)
# the C++ studies run their cases over calibrate's MPI pool: every rank execs the same binary.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -n "${OMPI_COMM_WORLD_SIZE:-}${PMIX_RANK:-}${PMI_SIZE:-}" ]; then
  rank="${OMPI_COMM_WORLD_RANK:-${PMIX_RANK:-${PMI_RANK:-0}}}"
  study="${1:-}"
  shift || true
  case "$study" in
    coverage) exec build/experiments/coverage_study "$@" ;;
    # The binaries themselves (their options, not the Python wrappers'); plot afterwards with
    # experiments/run.sh timestep --plot-only (or optimisers --plot-only).
    timestep) exec build/experiments/timestep_study "$@" ;;
    optimisers) exec build/experiments/optimiser_study "$@" ;;
    *)
      [ "$rank" = 0 ] && echo "run.sh: '$study' is not on the MPI pool (a Python driver of dem runs); run it without mpirun, with --jobs" >&2
      exit 2 ;;
  esac
fi
[ -x build/core/dem ] && [ -x build/experiments/bench_step ] || bash scripts/build.sh
study="${1:-}"
case "$study" in
  accuracy) shift; exec /usr/bin/python3 experiments/accuracy_study.py "$@" ;;
  fidelity) shift; exec /usr/bin/python3 experiments/fidelity_study.py "$@" ;;
  timestep) shift; exec /usr/bin/python3 experiments/timestep_study.py "$@" ;;
  optimisers) shift; exec /usr/bin/python3 experiments/optimiser_study.py "$@" ;;
  coverage) shift; [ -x build/experiments/coverage_study ] || bash scripts/build.sh; exec build/experiments/coverage_study "$@" ;;
  *) exec /usr/bin/python3 experiments/studies.py "$@" ;;
esac
