#!/usr/bin/env bash
# Builds the libFuzzer harnesses of tests/fuzz (clang, ASan + UBSan) in build-fuzz/ and runs each
# one for a while on a copy of its seed corpus. Exits non-zero if any harness finds a crash, a
# sanitizer report, a leak, a timeout or an out-of-memory input; the input is printed, and a
# crashing input replays with  build-fuzz/tests/fuzz/<harness> <file>.
#
# Usage: scripts/fuzz.sh [seconds-per-harness]      (default 20)
# Environment: FUZZ_TARGETS="fuzz_scene fuzz_stdb" (default: all), FUZZ_JOBS (build jobs, default
# nproc), FUZZ_ARGS (extra libFuzzer flags). Each harness runs in one process, on one core (no
# -jobs: libFuzzer would then fork a worker and send its output to ./fuzz-N.log).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-20}"
targets=(${FUZZ_TARGETS:-fuzz_json_reader fuzz_scene fuzz_sand_config fuzz_curve_csv fuzz_stdb})
build=build-fuzz

if ! command -v clang++ >/dev/null; then
  echo "fuzz: clang++ not found (scripts/deps.sh installs it)" >&2
  exit 1
fi
start=$SECONDS
CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRAINFIT_FUZZ=ON \
  -DGRAINFIT_SANITIZE=ON -DGRAINFIT_NATIVE=OFF >/dev/null
cmake --build "$build" --target "${targets[@]}" -j"${FUZZ_JOBS:-$(nproc)}"
echo "fuzz: build took $((SECONDS - start)) s"

dict_of() {
  case "$1" in
    fuzz_json_reader | fuzz_scene) echo tests/fuzz/dict/json.dict ;;
    fuzz_sand_config) echo tests/fuzz/dict/sand_config.dict ;;
    fuzz_curve_csv) echo tests/fuzz/dict/curve_csv.dict ;;
    fuzz_stdb) echo tests/fuzz/dict/stdb.dict ;;
  esac
}

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
failed=()
summary=()
for t in "${targets[@]}"; do
  run="$build/fuzz-run/$t"
  rm -rf "$run"
  mkdir -p "$run/corpus" "$run/artifacts"
  cp -r "tests/fuzz/corpus/${t#fuzz_}/." "$run/corpus/"
  echo "fuzz: $t for $seconds s"
  rc=0
  # -timeout: an input slower than 30 s counts as a hang; -rss_limit_mb: one above 2 GB as an OOM.
  "$build/tests/fuzz/$t" "$run/corpus" -dict="$(dict_of "$t")" -max_total_time="$seconds" -timeout=30 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$run/artifacts/" \
    ${FUZZ_ARGS:-} >"$run/log.txt" 2>&1 || rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$run/log.txt" | grep -o '[0-9]*$' || true)
  cov=$(grep -oE '(DONE|INITED) +cov: [0-9]+ ft: [0-9]+' "$run/log.txt" | tail -1 | sed -E 's/(DONE|INITED) +//' || true)
  summary+=("$t: ${execs:-?} executions, ${cov:-?}, corpus $(ls "$run/corpus" | wc -l) files")
  artifacts=$(find "$run/artifacts" -type f)
  if [ "$rc" -ne 0 ] || [ -n "$artifacts" ]; then
    failed+=("$t")
    echo "fuzz: $t FAILED (exit $rc); log: $run/log.txt" >&2
    grep -E 'ERROR: |runtime error|SUMMARY|Test unit written' "$run/log.txt" | head -20 >&2 || true
    for a in $artifacts; do echo "fuzz: input: $a (replay: $build/tests/fuzz/$t $a)" >&2; done
  fi
done

printf 'fuzz: %s\n' "${summary[@]}"
echo "fuzz: total $((SECONDS - start)) s"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: FAILED: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: no crash in ${#targets[@]} harnesses"
