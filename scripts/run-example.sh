#!/usr/bin/env bash
# The main job from a fresh clone: installs dependencies, builds, and calibrates the DEM model
# on the Table 2 twin (data/table2-twin/sand.json). Usage:
#   scripts/run-example.sh [sand.json] [--quick]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
config="data/table2-twin/sand_two_seeds.json"
args=()
for a in "$@"; do
  case "$a" in
    --*) args+=("$a") ;;
    *) config="$a" ;;
  esac
done
./build/calibrate/calibrate "$config" "${args[@]}"
