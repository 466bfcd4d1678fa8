#!/usr/bin/env bash
# One command from a fresh clone: installs dependencies, builds, runs the whole test suite, then
# fuzzes each file loader briefly (scripts/fuzz.sh: clang, ASan + UBSan, 15 s per harness).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
(cd build && ctest --output-on-failure -j"$(nproc)" --timeout 900)
if command -v clang++ >/dev/null; then
  bash scripts/fuzz.sh 15
else
  echo "test: clang++ not found; skipping the fuzz run"
fi
