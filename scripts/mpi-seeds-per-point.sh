#!/usr/bin/env bash
# The intervals against fidelity.seeds_per_point (README, "Calibrating over MPI"): the same
# calibration with m = 1, 2, 3 samples per point, over MPI workers, one after another.
#   scripts/mpi-seeds-per-point.sh [config (data/table2-twin/sand.json)] [calibrate options (--quick)]
# Environment: CALIBRATE (binary), OUT (scratch folder, default out/mpi-seeds-per-point),
# WORKERS (default 2), SEEDS (default "1 2 3").
set -euo pipefail
cd "$(dirname "$0")/.."
config="${1:-data/table2-twin/sand.json}"
shift || true
[ $# -gt 0 ] || set -- --quick
bin="${CALIBRATE:-build/calibrate/calibrate}"
out="${OUT:-out/mpi-seeds-per-point}"
workers="${WORKERS:-2}"
[ -x "$bin" ] || bash scripts/build.sh
mkdir -p "$out"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
dir=$(cd "$(dirname "$config")" && pwd)
for m in ${SEEDS:-1 2 3}; do
  # The config with the setting added, beside the original so that its relative paths hold.
  cfg="$dir/.seeds_per_point_$m.json"
  /usr/bin/python3 - "$config" "$cfg" "$m" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j.setdefault("fidelity", {})["seeds_per_point"] = int(sys.argv[3])
json.dump(j, open(sys.argv[2], "w"), indent=1)
PY
  rm -rf "$out/m$m"
  t0=$(date +%s)
  mpirun --oversubscribe -np $((workers + 1)) "$bin" "$cfg" "$@" --output "$out/m$m" > "$out/m$m.log" 2>&1
  echo "seeds_per_point $m: $(( $(date +%s) - t0 )) s" >&2
  rm -f "$cfg"
done
/usr/bin/python3 - "$out" ${SEEDS:-1 2 3} <<'PY'
import json, sys
out, ms = sys.argv[1], sys.argv[2:]
reports = {m: json.load(open(f"{out}/m{m}/report.json")) for m in ms}
names = [p["name"] for p in reports[ms[0]]["identifiability"]["parameters"]]
print("| parameter | " + " | ".join(f"m = {m}: value ± sd (determined)" for m in ms) + " |")
print("|---|" + "---|" * len(ms))
for n in names:
    cells = []
    for m in ms:
        p = next(p for p in reports[m]["identifiability"]["parameters"] if p["name"] == n)
        sd = p.get("sd")
        cells.append(f"{p['value']:.4g} ± {sd:.3g} ({'yes' if p['determined'] else 'no'})" if sd is not None
                     else f"{p['value']:.4g} (no sd)")
    print(f"| {n} | " + " | ".join(cells) + " |")
for key in ("phi_residual_deg", "phi_peak_deg", "n0"):
    print(f"| seed noise of {key} | " + " | ".join(
        f"{reports[m]['identifiability']['noise'][key]:.3g} (dof {reports[m]['identifiability']['noise']['dof']})"
        for m in ms) + " |")
print("| DEM runs | " + " | ".join(str(len(reports[m]["evaluations"])) for m in ms) + " |")
PY
