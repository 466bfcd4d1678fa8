#!/usr/bin/env python3
"""Optimisers: where methods fail (issue 6). Runs build/experiments/optimiser_study and draws
experiments/figures/optimisers.png:
  left: the best raw objective so far against DEM evaluations for each local method and for
        calibrate's staged procedure, with each method's chosen point re-run at seeds 2 and 3
        (open marker: mean, bar: the two values) and calibrate's final result as a star;
  right: the path of each method in (eta_r, phi_c), Table 2 marked.

    /usr/bin/python3 experiments/optimiser_study.py [--budget 40] [--binary PATH] [--plot-only]

Needs Debian's python3-matplotlib (scripts/deps.sh installs it), which belongs to /usr/bin/python3.
"""
import argparse
import csv
import math
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
COLOURS = {"neldermead": "tab:blue", "bobyqa": "tab:orange", "cobyla": "tab:green", "calibrate": "black"}
LABELS = {"neldermead": "Nelder-Mead (raw)", "bobyqa": "BOBYQA (raw)", "cobyla": "COBYLA (raw)",
          "calibrate": "calibrate (staged surrogates)"}
# Where each chosen point's knob label goes (points), so that nearby labels do not overlap.
LABEL_OFFSET = {"neldermead": (8, -12), "bobyqa": (8, 6), "cobyla": (-58, -4), "calibrate": (8, -14)}


def parse_args():
    a = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    a.add_argument("--binary", default=os.path.join(ROOT, "build", "experiments", "optimiser_study"))
    a.add_argument("--config", default=os.path.join(ROOT, "experiments", "scenes", "optimiser_twin.json"))
    a.add_argument("--out", default=os.path.join(ROOT, "experiments", "results", "optimisers"))
    a.add_argument("--figure", default=os.path.join(ROOT, "experiments", "figures", "optimisers.png"))
    a.add_argument("--budget", type=int, default=40, help="evaluations per local method")
    a.add_argument("--parallel", type=int, default=1)
    a.add_argument("--plot-only", action="store_true", help="draw from an existing --out folder")
    return a.parse_args()


def run_study(args):
    if not os.access(args.binary, os.X_OK):
        sys.exit(f"optimiser_study.py: {args.binary} is not an executable; build it or pass --binary")
    cmd = [args.binary, "--config", args.config, "--out", args.out, "--budget", str(args.budget),
           "--parallel", str(args.parallel)]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    # Run from the root so the binary's default cache folder (out/optimiser_study) is the same.
    r = subprocess.run(cmd, cwd=ROOT, env=env)
    if r.returncode == 2:
        sys.exit("optimiser_study.py: the study rejected its input (see above)")
    if r.returncode not in (0, 1):  # 1: a method found no finished run; the rest is still worth a plot
        sys.exit(f"optimiser_study.py: optimiser_study exited with {r.returncode}")


def read_csv(path):
    if not os.path.isfile(path):
        sys.exit(f"optimiser_study.py: {path} not found; run without --plot-only first")
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def as_float(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def search_rows(rows, method):
    """The method's distinct search runs, in order (a repeated point cost nothing)."""
    return [r for r in rows if r["method"] == method and r["role"] == "search" and r["repeat"] == "0"]


def best_so_far(values):
    out, best = [], math.inf
    for v in values:
        best = min(best, v)
        out.append(best)
    return out


def reference_values(config):
    import json
    with open(config) as f:
        ref = json.load(f).get("reference", {})
    return ref.get("eta_r"), ref.get("phi_c_deg")


def draw_convergence(ax, rows, summary, methods):
    for i, m in enumerate(methods):
        s = search_rows(rows, m)
        if not s:
            continue
        x = [int(r["evaluation"]) for r in s]
        y = best_so_far(as_float(r["objective"]) for r in s)
        style = dict(color=COLOURS.get(m, "grey"), lw=1.6 if m != "calibrate" else 1.0)
        if m == "calibrate":
            style["ls"] = "--"
        label = LABELS.get(m, m) + (": best run so far" if m == "calibrate" else "")
        ax.step(x, y, where="post", label=label, **style)
        row = summary.get(m)
        if not row:
            continue
        n, chosen = int(row["search_evaluations"]), as_float(row["best_raw_objective"])
        re = [as_float(row["reeval_seed2"]), as_float(row["reeval_seed3"])]
        xm = n + 0.5 + 0.5 * i  # beside the curve's end, shifted per method so the bars do not overlap
        if m == "calibrate":
            ax.plot(n, chosen, "*", ms=15, color="black", zorder=5, label="calibrate: final point, seed 1")
        ax.errorbar([xm], [sum(re) / 2], yerr=[[sum(re) / 2 - min(re)], [max(re) - sum(re) / 2]], fmt="o", mfc="white",
                    color=COLOURS.get(m, "grey"), ms=7, capsize=3, zorder=4)
    t2 = summary.get("table2")
    if t2:
        vals = [as_float(t2[k]) for k in ("best_raw_objective", "reeval_seed2", "reeval_seed3")]
        ax.axhline(sum(vals) / 3, color="tab:red", ls=":", lw=1.2, label="Table 2 parameters (mean of seeds 1-3)")
    ax.plot([], [], "o", mfc="white", color="grey", label="chosen point re-run, seeds 2-3 (mean, range)")
    ax.set_xlabel("DEM evaluations (distinct runs)")
    ax.set_ylabel("misfit RMS(q)/q_peak + RMS(εv)/εv range")
    ax.set_title("best raw objective so far")
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    ax.grid(alpha=0.3)


def draw_paths(ax, rows, summary, methods, config):
    for m in methods:
        s = search_rows(rows, m)
        if not s:
            continue
        c = COLOURS.get(m, "grey")
        eta = [as_float(r["eta_r"]) for r in s]
        phi = [as_float(r["phi_c_deg"]) for r in s]
        ax.plot(eta, phi, "-o", color=c, lw=0.8, ms=3, alpha=0.7, label=LABELS.get(m, m))
        row = summary.get(m)
        if row:
            xy = (as_float(row["eta_r"]), as_float(row["phi_c_deg"]))
            ax.plot(*xy, "*" if m == "calibrate" else "D", color=c, ms=14 if m == "calibrate" else 8, mec="white", zorder=5)
            # The third parameter, which the plane does not show.
            ax.annotate(f"k = {as_float(row['knob']):+.2f}", xy, xytext=LABEL_OFFSET.get(m, (6, 6)), textcoords="offset points", fontsize=7.5,
                        color=c)
    eta_ref, phi_ref = reference_values(config)
    if eta_ref is not None and phi_ref is not None:
        ax.plot(eta_ref, phi_ref, "P", color="tab:red", ms=13, mec="white", zorder=6, label="Table 2 (ηr 0.22, φc 25°)")
    s0 = [r for r in rows if r["role"] == "search" and r["method"] in ("neldermead", "bobyqa", "cobyla")]
    if s0:
        ax.plot(as_float(s0[0]["eta_r"]), as_float(s0[0]["phi_c_deg"]), "s", mfc="none", mec="grey", ms=11,
                label="start of the local methods")
    ax.set_xlabel("rolling friction ηr")
    ax.set_ylabel("contact friction φc (°)")
    ax.set_title("parameters evaluated (diamond/star: chosen point)")
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3)
    ax.grid(alpha=0.3)


def main():
    args = parse_args()
    if not args.plot_only:
        run_study(args)
    rows = read_csv(os.path.join(args.out, "evaluations.csv"))
    summary = {r["method"]: r for r in read_csv(os.path.join(args.out, "summary.csv"))}
    methods = [m for m in ("neldermead", "bobyqa", "cobyla", "calibrate") if m in summary]
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 6.4))
    draw_convergence(a, rows, summary, methods)
    draw_paths(b, rows, summary, methods, args.config)
    fig.suptitle("Local derivative-free methods on the raw DEM misfit against calibrate's staged procedure "
                 "(drained 200 kPa, Table 2 twin)", fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(args.figure), exist_ok=True)
    fig.savefig(args.figure, dpi=130)
    print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
