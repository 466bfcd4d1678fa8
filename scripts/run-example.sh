#!/usr/bin/env bash
# The main job from a fresh clone: installs dependencies, builds, and runs one virtual drained
# triaxial test of the Table 2 twin (2,000 spheres, Pc = 200 kPa, σA = 200 kPa during
# compaction, I = 1.65e-4, to 30 %). Pass another scene file to run that instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
scene="${1:-data/table2-twin/dem_drained_200kPa.json}"
./build/core/dem run "$scene"
