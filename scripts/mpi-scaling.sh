#!/usr/bin/env bash
# Wall time of one calibration serial and over 2 and 3 MPI workers (README, "Calibrating over
# MPI"), each from an empty output folder, one after another; the load average before each run
# is printed, since other jobs on the machine change the figures.
#   scripts/mpi-scaling.sh [config (data/table2-twin/sand.json)] [extra calibrate options, e.g. --quick]
# Environment: CALIBRATE (binary, default build/calibrate/calibrate), OUT (scratch folder,
# default out/mpi-scaling), WORKERS (default "2 3"). Prints one table row per run, and the
# projection of scripts/mpi-projection.py from the serial run's report.json.
set -euo pipefail
cd "$(dirname "$0")/.."
config="${1:-data/table2-twin/sand.json}"
shift || true
bin="${CALIBRATE:-build/calibrate/calibrate}"
out="${OUT:-out/mpi-scaling}"
workers="${WORKERS:-2 3}"
[ -x "$bin" ] || bash scripts/build.sh
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
rows=()
run() {  # label, output folder, command...
  local label="$1" dir="$2"
  shift 2
  rm -rf "$dir"
  local load
  load=$(cut -d' ' -f1-3 /proc/loadavg)
  local t0 t1
  t0=$(date +%s.%N)
  "$@" > "$dir.log" 2>&1
  t1=$(date +%s.%N)
  local wall
  wall=$(echo "$t1 - $t0" | bc)
  rows+=("| $label | $(printf '%.0f' "$wall") s | $load |")
  echo "$label: $(printf '%.0f' "$wall") s (load average before: $load)" >&2
}
run "serial (--parallel 2, threads)" "$out/serial" "$bin" "$config" "$@" --output "$out/serial"
for w in $workers; do
  run "mpirun -np $((w + 1)) ($w workers)" "$out/mpi$w" \
    mpirun --oversubscribe -np $((w + 1)) "$bin" "$config" "$@" --output "$out/mpi$w"
done
echo "| run | wall | load average before (1, 5, 15 min) |"
echo "|---|---|---|"
printf '%s\n' "${rows[@]}"
# Same answer on every K: the fitted parameters and evaluations of each MPI run against serial.
for w in $workers; do
  /usr/bin/python3 - "$out/serial/report.json" "$out/mpi$w/report.json" <<'PY'
import json, sys
def determined(p):
    j = json.load(open(p))
    for k in ("wall_time_s", "provenance", "config"):
        j.pop(k, None)
    for e in j["evaluations"]:
        e.pop("wall_s")
    return j
a, b = determined(sys.argv[1]), determined(sys.argv[2])
print(f"{sys.argv[2]}: {'bit-identical to serial' if a == b else 'DIFFERS from serial'}"
      f" ({len(a['evaluations'])} evaluations)")
PY
done
/usr/bin/python3 scripts/mpi-projection.py "$out/serial/report.json" "$out/serial.log" 1 2 3 8 32 128
