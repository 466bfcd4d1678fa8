#!/usr/bin/env bash
# A Slurm batch script for one calibration over MPI (README, "Calibrating over MPI"):
#   sbatch scripts/slurm-calibrate.sh data/table2-twin/sand.json [calibrate options]
# One task per rank: rank 0 runs the stages and writes the cache and the report (so `output`
# must be on a disk rank 0's node can write); every other task computes one DEM evaluation at a
# time on one core. Every rank reads the same sand.json and its curve files, so they must be
# visible on every node (a shared file system, or the same copy on each). The largest batch of a
# calibration sets how many workers can be busy at once; fidelity.seeds_per_point multiplies it.
#SBATCH --job-name=grainfit-calibrate
#SBATCH --ntasks=9
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=calibrate-%j.log
set -euo pipefail
config="${1:?usage: sbatch scripts/slurm-calibrate.sh sand.json [calibrate options]}"
shift
bin="${CALIBRATE:-build/calibrate/calibrate}"
# srun starts the ranks through PMIx (or PMI-2, whichever this Slurm's Open MPI was built
# with: `srun --mpi=list`); calibrate starts MPI only when a launcher set the rank's
# environment, so the same binary also runs serially outside srun. A job killed by its time
# limit or a lost node resumes from the cache: submit the same command again.
srun --mpi="${SLURM_MPI_TYPE:-pmix}" "$bin" "$config" "$@"
