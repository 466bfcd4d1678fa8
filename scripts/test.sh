#!/usr/bin/env bash
# One command from a fresh clone: installs dependencies, builds, fuzzes each file loader briefly
# (scripts/fuzz.sh: clang, ASan + UBSan, 15 s per harness), then runs the whole test suite
# (ctest last, so that its summary closes the output).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
if command -v clang++ >/dev/null; then
  bash scripts/fuzz.sh 15
else
  echo "test: clang++ not found; skipping the fuzz run"
fi
cd build && ctest --output-on-failure -j"$(nproc)" --timeout 900
