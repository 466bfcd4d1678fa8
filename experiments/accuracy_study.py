#!/usr/bin/env python3
"""Speed against accuracy (issue 6): how far does a cheaper drained test at the Table 2
parameters land from a converged reference, and what does it cost?

Levers varied one at a time around the calibration defaults (N = 2,000, I = 1e-3, Δt = 0.8 of
the eq. 20 bound): the number of spheres N, the inertia number I of the shear, and the Δt
safety factor. The reference is the largest, slowest setting (N = 4,000, I = 1e-4), over
several seeds. Every setting runs over the same seeds, so each error splits into

  * a systematic part: mean over seeds minus the reference mean (with its standard error), and
  * a statistical part: the standard deviation between seeds (what one run may be off by).

Cost is the CPU time of the run (user + system of the `dem` process, one thread), which the
other jobs on a shared machine disturb less than wall time; wall time is recorded too.

    /usr/bin/python3 experiments/accuracy_study.py [--seeds 3] [--jobs 2] [--plot-only]

writes experiments/results/accuracy/{runs.csv,summary.csv} and experiments/figures/accuracy.png.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import subprocess
import sys
import time

import h5py
import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEM = os.path.join(ROOT, "build", "core", "dem")
RESULTS = os.path.join(ROOT, "experiments", "results", "accuracy")
OUT = os.path.join(ROOT, "out", "studies", "accuracy")

# Table 2 of the paper; adhesion σA = Pc during compaction only.
TABLE2 = {"Ec_kPa": 2e5, "alpha_s": 0.2, "phi_c_deg": 25, "alpha_r": 7.5, "eta_r": 0.22}
PC_KPA = 200
DEFAULT = {"n": 2000, "inertia": 1e-3, "dt_safety": 0.8}
REFERENCE = {"n": 4000, "inertia": 1e-4, "dt_safety": 0.8}
SWEEPS = {
    "n": [250, 500, 1000, 2000, 4000, 10000],
    "inertia": [1e-2, 3e-3, 1e-3, 3e-4, 1e-4],
    "dt_safety": [0.4, 0.8, 0.95],
}
EPS_GRID = np.arange(0.5, 30.0001, 0.5)  # % axial strain, for the εv curve error


def setting_name(s):
    return f"n{s['n']}_I{s['inertia']:g}_dt{s['dt_safety']:g}"


def settings():
    """The reference, then each sweep around the defaults (duplicates removed)."""
    out = [dict(REFERENCE)]
    for key, values in SWEEPS.items():
        for v in values:
            s = dict(DEFAULT)
            s[key] = v
            if s not in out:
                out.append(s)
    return out


def scene(s, seed):
    name = f"{setting_name(s)}_s{seed}"
    return name, {
        "sample": {"n_particles": s["n"], "radius_range_m": [0.014, 0.026], "density_kg_m3": 2650, "seed": seed},
        "material": TABLE2,
        "Pc_kPa": PC_KPA,
        "preparation": {"sigmaA_kPa": PC_KPA},
        "numerics": {"dt_safety": s["dt_safety"]},
        "path": {"kind": "drained", "inertia_number": s["inertia"], "eps_a_max_pct": 30},
        "output": os.path.join(OUT, name),
    }


def run_one(item):
    s, seed = item
    name, sc = scene(s, seed)
    cases = os.path.join(RESULTS, "cases")
    os.makedirs(cases, exist_ok=True)
    f = os.path.join(cases, name + ".json")
    with open(f, "w") as fh:
        json.dump(sc, fh, indent=1)
    h5 = os.path.join(sc["output"], "history.h5")
    row = dict(s, seed=seed, case=name)
    t0 = time.time()
    log = os.path.join(cases, name + ".log")
    with open(log, "w") as fh:
        # os.wait4 gives this child's own CPU time, which a thread pool's getrusage cannot.
        p = subprocess.Popen([DEM, "run", f, "--quiet", "--threads", "1"], stdout=fh, stderr=fh,
                             env=dict(os.environ, OMP_NUM_THREADS="1"))
        _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    with open(log) as fh:
        err = fh.read()
    row.update(status=p.returncode, wall_s=round(time.time() - t0, 2), cpu_s=round(usage.ru_utime + usage.ru_stime, 2))
    if p.returncode != 0:
        row["error"] = err.strip().splitlines()[-1:] if err else "?"
        return row
    with h5py.File(h5, "r") as h:
        a = h["metadata"].attrs
        for k in ("n0", "phi_peak_deg", "phi_residual_deg", "path_steps", "compaction_steps"):
            row[k] = float(a[k])
        g = h["history"]
        e, ev = g["eps_a_pct"][()], g["eps_v_pct"][()]
    for x, y in zip(EPS_GRID, np.interp(EPS_GRID, e, ev)):
        row[f"ev{x:g}"] = float(y)
    return row


FAILED = {}  # setting name -> failed runs (e.g. a path that lost its confinement)


def read_runs():
    with open(os.path.join(RESULTS, "runs.csv")) as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        if int(r["status"]) != 0:
            name = setting_name({"n": int(r["n"]), "inertia": float(r["inertia"]), "dt_safety": float(r["dt_safety"])})
            FAILED[name] = FAILED.get(name, 0) + 1
            continue
        d = {k: (float(v) if k not in ("case", "error") and v != "" else v) for k, v in r.items()}
        d["n"] = int(d["n"])
        out.append(d)
    return out


def stats(vals):
    v = np.asarray(vals, float)
    return v.mean(), (v.std(ddof=1) if len(v) > 1 else 0.0)


def summarise(rows):
    groups = {}
    for r in rows:
        groups.setdefault(setting_name(r), []).append(r)
    ref = groups[setting_name(REFERENCE)]
    ref_ev = np.mean([[r[f"ev{x:g}"] for x in EPS_GRID] for r in ref], axis=0)
    ref_m = {k: stats([r[k] for r in ref]) for k in ("phi_peak_deg", "phi_residual_deg", "n0")}
    summary = []
    for name, g in groups.items():
        s = {k: g[0][k] for k in ("n", "inertia", "dt_safety")}
        s.update(setting=name, seeds=len(g), failed=FAILED.get(name, 0), cpu_s=float(np.median([r["cpu_s"] for r in g])),
                 wall_s=float(np.median([r["wall_s"] for r in g])))
        for k in ("phi_peak_deg", "phi_residual_deg", "n0"):
            m, sd = stats([r[k] for r in g])
            rm, rsd = ref_m[k]
            s[k] = m
            s[k + "_sd"] = sd
            s[k + "_bias"] = m - rm
            s[k + "_bias_se"] = math.sqrt(sd ** 2 / len(g) + rsd ** 2 / len(ref))
        # εv curve: RMS over 0.5-30 % of (mean curve − reference mean curve), and the mean of
        # the single runs' RMS distance to the setting's own mean curve (the seed scatter).
        evs = np.array([[r[f"ev{x:g}"] for x in EPS_GRID] for r in g])
        mean_ev = evs.mean(axis=0)
        s["ev_rms_bias_pct"] = float(np.sqrt(np.mean((mean_ev - ref_ev) ** 2)))
        s["ev_rms_sd_pct"] = float(np.mean(np.sqrt(np.mean((evs - mean_ev) ** 2, axis=1)))) if len(g) > 1 else 0.0
        # What one run of this setting is expected to be off by: sqrt(bias² + sd²).
        s["phi0_err_one_run"] = math.hypot(s["phi_residual_deg_bias"], s["phi_residual_deg_sd"])
        s["phip_err_one_run"] = math.hypot(s["phi_peak_deg_bias"], s["phi_peak_deg_sd"])
        s["ev_err_one_run_pct"] = math.hypot(s["ev_rms_bias_pct"], s["ev_rms_sd_pct"])
        summary.append(s)
    summary.sort(key=lambda s: s["cpu_s"])
    keys = list(summary[0].keys())
    with open(os.path.join(RESULTS, "summary.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for s in summary:
            w.writerow({k: (f"{v:.5g}" if isinstance(v, float) else v) for k, v in s.items()})
    return summary, groups, ref_ev


def paired_differences(rows):
    """Each setting at the default N minus the default itself, seed by seed (the same packing
    sheared two ways): mean ± standard error. If the seeds' scatter came from the packings alone,
    pairing would remove it; what is left is what the shear itself adds."""
    by = {(setting_name(r), int(r["seed"])): r for r in rows}
    out = []
    for s in settings():
        if s["n"] != DEFAULT["n"] or s == DEFAULT:
            continue
        d = {k: [] for k in ("phi_residual_deg", "phi_peak_deg", "ev10", "ev30")}
        for (name, seed), r in by.items():
            base = by.get((setting_name(DEFAULT), seed))
            if name == setting_name(s) and base:
                for k in d:
                    d[k].append(r[k] - base[k])
        row = {"setting": setting_name(s)}
        for k, v in d.items():
            if len(v) > 1:
                row[k + "_diff"] = float(np.mean(v))
                row[k + "_diff_se"] = float(np.std(v, ddof=1) / math.sqrt(len(v)))
        out.append(row)
    with open(os.path.join(RESULTS, "paired.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=sorted({k for r in out for k in r}, key=lambda k: (k != "setting", k)))
        w.writeheader()
        w.writerows(out)
    return out


def pareto(points):
    """Indices of the points not beaten in both cost and error (sorted by cost)."""
    front, best = [], math.inf
    for i in sorted(range(len(points)), key=lambda i: points[i][0]):
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def plot(summary, groups, ref_ev):
    os.makedirs(os.path.join(ROOT, "experiments", "figures"), exist_ok=True)
    fig, ax = plt.subplots(2, 2, figsize=(12, 9))
    lever = {"n": "N", "inertia": "I", "dt_safety": "Δt safety"}

    def label(s):
        diff = [f"{lever[k]}={s[k]:g}" for k in lever if s[k] != DEFAULT[k]]
        if s["setting"] == setting_name(REFERENCE):
            return "reference"
        text = ", ".join(diff) or "default"
        # A setting some of whose runs failed has no seed scatter to speak of: say so.
        return text + (f" ({s['seeds']} of {s['seeds'] + s['failed']} ran)" if s["failed"] else "")

    for a, (key, title) in zip(ax.flat[:3], [("phi0_err_one_run", "φ0 error of one run [°]"),
                                             ("phip_err_one_run", "φp error of one run [°]"),
                                             ("ev_err_one_run_pct", "εv curve RMS error of one run [%]")]):
        pts = [(s["cpu_s"], s[key]) for s in summary]
        for s, (x, y) in zip(summary, pts):
            colour = "k" if s["setting"] == setting_name(REFERENCE) else ("C3" if label(s) == "default" else "C0")
            a.plot(x, y, "o", color=colour)
            a.annotate(label(s), (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
        # The front only among settings whose runs all finished: a lone survivor has no scatter.
        whole = [i for i, s in enumerate(summary) if s["failed"] == 0]
        f = [whole[i] for i in pareto([pts[i] for i in whole])]
        a.plot([pts[i][0] for i in f], [pts[i][1] for i in f], "-", color="C2", lw=1.2,
               label="Pareto front (settings whose runs all finished)")
        a.set_xscale("log")
        a.set_xlabel("CPU time per drained test (compaction + shear to 30 %) [s]")
        a.set_ylabel(title)
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=8)
    a = ax[1, 1]
    for name, colour in ((setting_name(REFERENCE), "k"), (setting_name(DEFAULT), "C3"),
                         (setting_name(dict(DEFAULT, n=250)), "C0"), (setting_name(dict(DEFAULT, inertia=1e-2)), "C1")):
        for r in groups.get(name, []):
            a.plot(EPS_GRID, [r[f"ev{x:g}"] for x in EPS_GRID], color=colour, lw=0.8, alpha=0.7)
        if name in groups:
            a.plot([], [], color=colour, label=label(next(s for s in summary if s["setting"] == name)))
    a.plot(EPS_GRID, ref_ev, "k--", lw=2, label="reference mean")
    a.set_xlabel("εa [%]")
    a.set_ylabel("εv [%] (contraction > 0)")
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    fig.suptitle("Speed against accuracy: drained test at the Table 2 parameters, Pc = 200 kPa "
                 f"(reference N={REFERENCE['n']}, I={REFERENCE['inertia']:g}; one thread)")
    fig.tight_layout()
    fig.savefig(os.path.join(ROOT, "experiments", "figures", "accuracy.png"), dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--plot-only", action="store_true", help="redraw from experiments/results/accuracy/runs.csv")
    ap.add_argument("--only", help="rerun only this setting (e.g. n2000_I0.0001_dt0.8) and merge it into runs.csv")
    args = ap.parse_args()
    os.makedirs(RESULTS, exist_ok=True)
    if not args.plot_only:
        if not os.path.exists(DEM):
            sys.exit(f"{DEM} not found: build first (bash scripts/build.sh)")
        items = [(s, seed) for s in settings() for seed in range(1, args.seeds + 1)
                 if not args.only or setting_name(s) == args.only]
        if not items:
            sys.exit(f"--only {args.only}: no such setting; settings: {', '.join(setting_name(s) for s in settings())}")
        # Longest first, so that the two cores finish together.
        items.sort(key=lambda it: -it[0]["n"] / it[0]["inertia"] ** 0.9)
        rows = []
        with cf.ThreadPoolExecutor(max_workers=args.jobs) as ex:
            for row in ex.map(run_one, items):
                print(f"  {row['case']}: status {row['status']}, cpu {row['cpu_s']} s, wall {row['wall_s']} s", flush=True)
                rows.append(row)
        if args.only:  # keep every other setting's runs as they were
            with open(os.path.join(RESULTS, "runs.csv")) as fh:
                rows = [r for r in csv.DictReader(fh) if setting_name(
                    {"n": int(r["n"]), "inertia": float(r["inertia"]), "dt_safety": float(r["dt_safety"])}) != args.only] + rows
        keys = sorted({k for r in rows for k in r}, key=lambda k: (k.startswith("ev"), k))
        with open(os.path.join(RESULTS, "runs.csv"), "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
    runs = read_runs()
    summary, groups, ref_ev = summarise(runs)
    plot(summary, groups, ref_ev)
    print(f"paired against the default (same seeds, N = {DEFAULT['n']}): Δφ0, Δφp (°), Δεv at 10 % and 30 % (%)")
    for r in paired_differences(runs):
        keys = ("phi_residual_deg", "phi_peak_deg", "ev10", "ev30")
        print(f"  {r['setting']:>22}: " + ("  ".join(f"{r[k + '_diff']:+.2f} ± {r[k + '_diff_se']:.2f}" for k in keys)
                                           if all(k + "_diff" in r for k in keys) else "fewer than 2 seeds ran"))
    for s in summary:
        print(f"{s['setting']:>26}: {s['seeds']} ok, {s['failed']} failed; cpu {s['cpu_s']:7.1f} s  φ0 {s['phi_residual_deg']:.2f}±{s['phi_residual_deg_sd']:.2f} "
              f"(bias {s['phi_residual_deg_bias']:+.2f})  φp {s['phi_peak_deg']:.2f}±{s['phi_peak_deg_sd']:.2f} "
              f"(bias {s['phi_peak_deg_bias']:+.2f})  εv rms bias {s['ev_rms_bias_pct']:.2f} sd {s['ev_rms_sd_pct']:.2f}  "
              f"n0 {s['n0']:.4f}±{s['n0_sd']:.4f}")


if __name__ == "__main__":
    main()
