#!/usr/bin/env python3
"""The calibration's default fidelity (issue 12, item 4): can the cheaper candidates be told
apart from the current default at the precision the calibration needs?

The accuracy study (accuracy_study.py) varied one lever at a time with 3 seeds per setting,
too few to rank settings whose differences are below one run's scatter. This study takes the
few candidate defaults, runs each over the same SEEDS (16 by default) for both preparations the
Table 2 twin calibrates on, and compares each candidate with the current default:

  * loose: adhesion σA = Pc = 200 kPa during compaction (the twin's loose group), φ0 sets ηr;
  * dense: lubricated compaction (φc,comp = 5°, no adhesion; the twin's dense group), φp sets φc.

Each candidate's difference from the default is a difference of two means over independent
runs (the shear is chaotic: the accuracy study found the same packing sheared two ways no
closer than two packings), with its standard error from the two seed spreads.

    /usr/bin/python3 experiments/fidelity_study.py [--seeds 16] [--jobs 2] [--report-only]
    # more seeds for some settings, merged into the stored runs:
    /usr/bin/python3 experiments/fidelity_study.py --first-seed 17 --seeds 32 --only loose:2000:1e-3,loose:2000:1e-2

writes experiments/results/fidelity/{runs.csv,summary.csv,NOTES.md} and
experiments/figures/fidelity.png. Needs Debian's python3-numpy, -matplotlib and -h5py.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import subprocess
import time

import h5py
import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEM = os.environ.get("GRAINFIT_DEM", os.path.join(ROOT, "build", "core", "dem"))
RESULTS = os.path.join(ROOT, "experiments", "results", "fidelity")
OUT = os.path.join(ROOT, "out", "studies", "fidelity")

TABLE2 = {"Ec_kPa": 2e5, "alpha_s": 0.2, "phi_c_deg": 25, "alpha_r": 7.5, "eta_r": 0.22}
PC_KPA = 200
PREPARATIONS = {
    "loose": {"sigmaA_kPa": PC_KPA},
    "dense": {"sigmaA_kPa": 0, "phi_c_comp_deg": 5},
}
DEFAULT = (2000, 1e-3)
CANDIDATES = [DEFAULT, (2000, 3e-3), (2000, 1e-2), (1000, 1e-2)]
RESIDUAL_FROM_PCT = 25


def name_of(prep, n, inertia, seed):
    return f"{prep}_n{n}_I{inertia:g}_s{seed}"


def scene(prep, n, inertia, seed):
    return {
        "sample": {"n_particles": n, "radius_range_m": [0.014, 0.026], "density_kg_m3": 2650, "seed": seed},
        "material": TABLE2,
        "Pc_kPa": PC_KPA,
        "preparation": PREPARATIONS[prep],
        "numerics": {"dt_safety": 0.8},
        "path": {"kind": "drained", "inertia_number": inertia, "eps_a_max_pct": 30,
                 "residual_from_pct": RESIDUAL_FROM_PCT},
        "output": os.path.join(OUT, name_of(prep, n, inertia, seed)),
    }


def run_one(item):
    prep, n, inertia, seed = item
    name = name_of(prep, n, inertia, seed)
    cases = os.path.join(RESULTS, "cases")
    os.makedirs(cases, exist_ok=True)
    sc = scene(prep, n, inertia, seed)
    f = os.path.join(cases, name + ".json")
    with open(f, "w") as fh:
        json.dump(sc, fh, indent=1)
    row = {"prep": prep, "n": n, "inertia": inertia, "seed": seed}
    log = os.path.join(cases, name + ".log")
    t0 = time.time()
    with open(log, "w") as fh:
        # os.wait4 gives the child's own CPU time: less disturbed by other jobs than wall time.
        p = subprocess.Popen([DEM, "run", f, "--quiet", "--threads", "1"], stdout=fh, stderr=fh)
        _, status, usage = os.wait4(p.pid, 0)
    row.update(status=os.waitstatus_to_exitcode(status), wall_s=round(time.time() - t0, 2),
               cpu_s=round(usage.ru_utime + usage.ru_stime, 2))
    if row["status"] != 0:
        with open(log) as fh:
            lines = fh.read().strip().splitlines()
        row["error"] = lines[-1] if lines else "?"
        return row
    with h5py.File(os.path.join(sc["output"], "history.h5"), "r") as h:
        a = h["metadata"].attrs
        for k in ("n0", "phi_peak_deg", "phi_residual_deg", "max_servo_error"):
            row[k] = float(a[k])
        ev = h["history"]["eps_v_pct"][()]
        row["eps_v_end_pct"] = float(ev[-1])
    return row


FIELDS = ["prep", "n", "inertia", "seed", "status", "wall_s", "cpu_s", "n0", "phi_peak_deg", "phi_residual_deg",
          "max_servo_error", "eps_v_end_pct", "error"]


def read_runs():
    with open(os.path.join(RESULTS, "runs.csv")) as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        r["n"], r["seed"], r["status"] = int(r["n"]), int(r["seed"]), int(r["status"])
        for k in FIELDS[2:]:
            if k not in ("seed", "status", "error") and r.get(k, "") != "":
                r[k] = float(r[k])
    return rows


def mean_sd(v):
    v = np.asarray(v, float)
    return float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else 0.0, len(v)


def summarise(rows):
    """Per preparation and setting: mean, sd, n of each metric; the difference from the
    default with its standard error and Welch's t."""
    out = []
    metrics = ("phi_residual_deg", "phi_peak_deg", "n0", "eps_v_end_pct", "cpu_s", "max_servo_error")
    for prep in PREPARATIONS:
        base = [r for r in rows if r["prep"] == prep and (r["n"], r["inertia"]) == DEFAULT and r["status"] == 0]
        for n, inertia in CANDIDATES:
            sel = [r for r in rows if r["prep"] == prep and (r["n"], r["inertia"]) == (n, inertia)]
            ok = [r for r in sel if r["status"] == 0]
            s = {"prep": prep, "n": n, "inertia": inertia, "runs": len(sel), "failed": len(sel) - len(ok)}
            for m in metrics:
                mu, sd, k = mean_sd([r[m] for r in ok]) if ok else (math.nan, math.nan, 0)
                s[m + "_mean"], s[m + "_sd"] = mu, sd
                if m in ("phi_residual_deg", "phi_peak_deg", "n0", "eps_v_end_pct") and ok and base:
                    bm, bs, bk = mean_sd([r[m] for r in base])
                    se = math.sqrt(sd * sd / k + bs * bs / bk)
                    s[m + "_diff"], s[m + "_diff_se"] = mu - bm, se
            s["max_servo_error_max"] = max((r["max_servo_error"] for r in ok), default=math.nan)
            out.append(s)
    return out


def write_summary(summary):
    keys = list(summary[0].keys())
    for s in summary:
        keys += [k for k in s if k not in keys]
    with open(os.path.join(RESULTS, "summary.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for s in summary:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in s.items()})


def table(summary):
    lines = ["| prep | N | I | runs (failed) | CPU per test | φ0 mean ± sd | Δφ0 vs default ± se | φp mean ± sd "
             "| Δφp ± se | n0 mean ± sd | largest servo error |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summary:
        def diff(m):
            return "–" if (s["n"], s["inertia"]) == DEFAULT else f"{s[m + '_diff']:+.2f} ± {s[m + '_diff_se']:.2f}°"
        lines.append(
            f"| {s['prep']} | {s['n']} | {s['inertia']:g} | {s['runs']} ({s['failed']}) | {s['cpu_s_mean']:.1f} s "
            f"| {s['phi_residual_deg_mean']:.2f} ± {s['phi_residual_deg_sd']:.2f}° | {diff('phi_residual_deg')} "
            f"| {s['phi_peak_deg_mean']:.2f} ± {s['phi_peak_deg_sd']:.2f}° | {diff('phi_peak_deg')} "
            f"| {s['n0_mean']:.4f} ± {s['n0_sd']:.4f} | {100 * s['max_servo_error_max']:.2f} % |")
    return "\n".join(lines)


def plot(summary, path):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, (prep, metric, label) in zip(axes, [("loose", "phi_residual_deg", "φ0 (loose, sets ηr)"),
                                                ("dense", "phi_peak_deg", "φp (dense, sets φc)")]):
        rows = [s for s in summary if s["prep"] == prep]
        for s in rows:
            x = s["cpu_s_mean"]
            k = max(1, s["runs"] - s["failed"])
            ax.errorbar(x, s[metric + "_mean"], yerr=s[metric + "_sd"] / math.sqrt(k), fmt="o", capsize=4,
                        label=f"N {s['n']}, I {s['inertia']:g}")
        ax.set_xscale("log")
        ax.set_xlabel("CPU time per drained test (s)")
        ax.set_ylabel(label + ", mean ± se (deg)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle("Candidate calibration fidelities, Table 2 parameters, Pc = 200 kPa (grainfit)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--only", default="", help="prep:N:I,... (default: every preparation and candidate)")
    ap.add_argument("--report-only", action="store_true", help="summarise the stored runs.csv again")
    args = ap.parse_args()
    os.makedirs(RESULTS, exist_ok=True)
    if not args.report_only:
        chosen = [(prep, n, inertia) for prep in PREPARATIONS for n, inertia in CANDIDATES]
        if args.only:
            wanted = [(p, int(n), float(i)) for p, n, i in (x.split(":") for x in args.only.split(","))]
            chosen = [c for c in chosen if c in wanted]
            if len(chosen) != len(wanted):
                ap.error(f"--only: each item is prep:N:I of a candidate {CANDIDATES} with prep in {list(PREPARATIONS)}")
        seeds = range(args.first_seed, args.first_seed + args.seeds)
        items = [(prep, n, inertia, seed) for seed in seeds for prep, n, inertia in chosen]
        stored = read_runs() if os.path.exists(os.path.join(RESULTS, "runs.csv")) else []
        new = {(p, n, i, sd) for p, n, i, sd in items}
        rows = [r for r in stored if (r["prep"], r["n"], r["inertia"], r["seed"]) not in new]
        t0 = time.time()
        with cf.ThreadPoolExecutor(args.jobs) as pool:
            for k, row in enumerate(pool.map(run_one, items), 1):
                rows.append(row)
                print(f"{k}/{len(items)} {row['prep']} N {row['n']} I {row['inertia']:g} seed {row['seed']}: "
                      f"{'ok' if row['status'] == 0 else 'FAILED ' + row.get('error', '')} ({time.time() - t0:.0f} s)",
                      flush=True)
        rows.sort(key=lambda r: (r["prep"], r["n"], r["inertia"], r["seed"]))
        with open(os.path.join(RESULTS, "runs.csv"), "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=FIELDS)
            w.writeheader()
            for r in rows:
                w.writerow({k: r.get(k, "") for k in FIELDS})
    summary = summarise(read_runs())
    write_summary(summary)
    text = table(summary)
    print(text)
    os.makedirs(os.path.join(ROOT, "experiments", "figures"), exist_ok=True)
    plot(summary, os.path.join(ROOT, "experiments", "figures", "fidelity.png"))


if __name__ == "__main__":
    main()
