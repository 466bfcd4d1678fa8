#!/usr/bin/env python3
"""Time step: where it fails (issue 6). Runs build/experiments/timestep_study and draws
experiments/figures/timestep.png.

The C++ study prepares one sample per material (αs, αr) and shears copies of it with time steps
Δt = ratio · Δt_crit, Δt_crit from eq. 20 or from Kn alone. Everything here is plotted against
the TRUE ratio Δt / Δt_crit,eq20, so a Kn-only run lands where its real step puts it.

    /usr/bin/python3 experiments/timestep_study.py [--n 500] [--inertia 1e-2,1e-3] [--plot-only]

The first inertia number writes experiments/results/timestep/summary.csv (the study of the
issue); every further one writes experiments/results/timestep/inertia_<I>/summary.csv and adds a
row of panels. Needs Debian's python3-numpy and python3-matplotlib (/usr/bin/python3).
"""
import argparse
import csv
import math
import os
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.lines as mlines  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.transforms as mtransforms  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BINARY = os.path.join(ROOT, "build", "experiments", "timestep_study")
OUT = os.path.join(ROOT, "experiments", "results", "timestep")
FIGURE = os.path.join(ROOT, "experiments", "figures", "timestep.png")

MATERIALS = [(0.2, 0.0), (0.2, 1.25), (0.2, 7.5), (0.8, 0.0), (0.8, 1.25), (0.8, 7.5)]
TABLE2 = (0.2, 7.5)
COLOURS = dict(zip(MATERIALS, ["#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#ff7f0e", "#8c564b"]))
METHOD_STYLE = {
    "eq20": dict(marker="o", linestyle="-", fillstyle="full", label="Δt from eq. 20"),
    "kn_only": dict(marker="s", linestyle="--", fillstyle="none", label="Δt from Kn only"),
}
Q_ERROR_FLOOR_PCT = 0.01  # errors below this are drawn on it (log axis)


def study_dir(out, inertia, first):
    return out if first else os.path.join(out, "inertia_" + inertia)


def run_study(args, inertia, directory):
    command = [args.binary, "--n", str(args.n), "--threads", str(args.threads), "--eps-a-pct", str(args.eps_a_pct),
               "--inertia", inertia, "--out", directory]
    print("$ " + " ".join(command), flush=True)
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads))
    start = time.time()
    result = subprocess.run(command, env=env)
    wall = time.time() - start
    print(f"  I = {inertia}: {wall:.1f} s wall, exit status {result.returncode}", flush=True)
    if result.returncode != 0:
        sys.exit(f"{args.binary} failed with status {result.returncode}")
    return wall


def number(text):
    return float(text) if text not in ("", "nan") else math.nan


def read_summary(directory):
    with open(os.path.join(directory, "summary.csv")) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r["material"] = (float(r["alpha_s"]), float(r["alpha_r"]))
        for key in ("step_ratio", "dt_over_eq20", "spin_ratio_mean", "spin_ratio_max", "q_late_error", "eps_a_pct",
                    "inertia_number"):
            r[key] = number(r[key])
        r["diverged"] = r["status"] != "ok"
    return rows


def read_series(directory):
    series = {}
    with open(os.path.join(directory, "series.csv")) as f:
        for r in csv.DictReader(f):
            key = ((float(r["alpha_s"]), float(r["alpha_r"])), r["method"], float(r["step_ratio"]))
            series.setdefault(key, []).append((float(r["eps_a_pct"]), float(r["q_kPa"]), float(r["spin_ratio"])))
    return series


def material_label(m):
    text = f"αs = {m[0]:g}, αr = {m[1]:g}"
    return text + " (Table 2)" if m == TABLE2 else text


def mark_stability_bound(ax):
    ax.axvline(1.0, color="black", linestyle=":", linewidth=1.2)
    ax.axvspan(1.0, 100, color="#d62728", alpha=0.06, linewidth=0)
    ax.text(1.03, 0.02, "eq. 20 bound", transform=mtransforms.blended_transform_factory(ax.transData, ax.transAxes),
            fontsize=8, rotation=90, va="bottom")


def plot_against_true_ratio(ax, rows, value, diverged_band_y, ylabel, title):
    """One line per (material, method) through its finished runs; diverged runs as × on a band."""
    band = mtransforms.blended_transform_factory(ax.transData, ax.transAxes)
    for m in MATERIALS:
        for method, style in METHOD_STYLE.items():
            runs = sorted((r for r in rows if r["material"] == m and r["method"] == method),
                          key=lambda r: r["dt_over_eq20"])
            points = [(r["dt_over_eq20"], value(r)) for r in runs if not r["diverged"] and not math.isnan(value(r))]
            if points:
                xs, ys = zip(*points)
                ax.plot(xs, ys, color=COLOURS[m], marker=style["marker"], linestyle=style["linestyle"],
                        fillstyle=style["fillstyle"], markersize=5, linewidth=1.1)
            for r in runs:
                if r["diverged"]:
                    ax.plot(r["dt_over_eq20"], diverged_band_y, transform=band, marker="x", color=COLOURS[m],
                            markersize=7, markeredgewidth=1.6 if method == "eq20" else 1.0, clip_on=False)
    ax.text(0.015, diverged_band_y, "kDiverged ×", transform=ax.transAxes, fontsize=8, va="center", color="0.3")
    ax.set_xscale("log")
    ax.set_xlim(0.2, 40)
    ax.set_yscale("log")
    ax.set_xlabel("true Δt / Δt_crit,eq20")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.25)
    mark_stability_bound(ax)


def q_error_pct(r):
    e = r["q_late_error"]
    if math.isnan(e) or (r["method"] == "eq20" and r["step_ratio"] == 0.25):
        return math.nan  # the reference run itself
    return max(abs(e) * 100, Q_ERROR_FLOOR_PCT)


def draw(args, studies):
    n_rows = len(studies)
    fig, axes = plt.subplots(n_rows, 4, figsize=(20, 4.6 * n_rows + 0.8), squeeze=False,
                             gridspec_kw=dict(width_ratios=[1.15, 1.15, 1, 1]))
    for row, (inertia, directory) in enumerate(studies):
        rows = read_summary(directory)
        series = read_series(directory)
        n = rows[0]["n_particles"]
        tag = f"N = {n}, I = {inertia}, drained to εa = {args.eps_a_pct:g} %"

        # (a) spin ratio: time average after the first tenth of the strain, the max shown alone.
        ax = axes[row][0]
        plot_against_true_ratio(ax, rows, lambda r: r["spin_ratio_mean"], 0.95,
                                "spin ratio rms|ω|·r̄ / rms|v| (mean over run)", f"(a) spurious spins — {tag}")
        table2 = [r for r in rows if r["material"] == TABLE2 and r["method"] == "kn_only" and r["step_ratio"] == 0.8]
        if table2 and not table2[0]["diverged"]:
            r = table2[0]
            ax.annotate(f"Table 2, Kn-only at safety 0.8\n= {r['dt_over_eq20']:.2f}× eq. 20",
                        xy=(r["dt_over_eq20"], r["spin_ratio_mean"]), xytext=(0.03, 0.55), textcoords="axes fraction",
                        fontsize=8, arrowprops=dict(arrowstyle="->", color="0.3"))

        # (b) q error against the finest eq. 20 run of the same material.
        ax = axes[row][1]
        plot_against_true_ratio(ax, rows, q_error_pct, 0.95, "|q − q_ref| / q_ref (%), q averaged over the last third",
                                "(b) deviator error against eq. 20 at Δt/Δt_crit = 0.25")
        # The chaotic scatter between stable runs (true ratio ≤ 1): the level below which a q
        # error means nothing. Without rolling resistance q fluctuates far more (stick-slip).
        # The run at eq. 20 × 1 averages 1.001× (the bound is refreshed every 50 steps): a 2 %
        # tolerance keeps it among them.
        for rolling, dash in ((True, "-."), (False, ":")):
            stable = [q_error_pct(r) for r in rows if not r["diverged"] and r["dt_over_eq20"] <= 1.02
                      and (r["material"][1] > 0) == rolling and not math.isnan(q_error_pct(r))]
            if stable:
                ax.axhline(max(stable), color="0.35", linestyle=dash, linewidth=1)
                ax.text(38, max(stable) * 1.12, f"scatter of runs at ≤ 1×, αr {'>' if rolling else '='} 0: "
                        f"{max(stable):.1f} %", fontsize=8, color="0.3", ha="right")
        if table2 and not table2[0]["diverged"]:
            r = table2[0]
            ax.annotate("Table 2, Kn-only, safety 0.8", xy=(r["dt_over_eq20"], q_error_pct(r)), xytext=(0.03, 0.8),
                        textcoords="axes fraction", fontsize=8, arrowprops=dict(arrowstyle="->", color="0.3"))
        ax.set_ylim(Q_ERROR_FLOOR_PCT * 0.7, 400)

        # (c), (d) Table 2 curves: q and the spin ratio along the shear.
        picks = [("eq20", 0.8), ("eq20", 1.5), ("kn_only", 0.5), ("kn_only", 0.8)]
        shades = ["black", "#1f77b4", "#ff7f0e", "#d62728"]
        for (method, ratio), colour in zip(picks, shades):
            points = series.get((TABLE2, method, ratio))
            if not points:
                continue
            run = next(r for r in rows if r["material"] == TABLE2 and r["method"] == method and r["step_ratio"] == ratio)
            reference = next(r for r in rows if r["material"] == TABLE2 and r["method"] == "eq20"
                             and r["step_ratio"] == 0.25)
            label = f"{'eq. 20' if method == 'eq20' else 'Kn only'} × {ratio:g} = {run['dt_over_eq20']:.2f}× eq. 20"
            if run["diverged"]:
                label += " (diverged)"
            else:  # what each run would show a user: the q error, and the spins against the reference
                label += (f": Δq {run['q_late_error'] * 100:+.1f} %, "
                          f"spin ×{run['spin_ratio_mean'] / reference['spin_ratio_mean']:.1f}")
            eps, q, spin = zip(*points)
            style = "-" if method == "eq20" else "--"
            axes[row][2].plot(eps, q, style, color=colour, linewidth=1.3, label=label)
            axes[row][3].plot(eps, spin, style, color=colour, linewidth=1.1, label=label)
        axes[row][2].set_title("(c) Table 2 material: q along the shear", fontsize=10)
        axes[row][2].set_xlabel("εa (%)")
        axes[row][2].set_ylabel("q (kPa)")
        axes[row][2].legend(fontsize=8, loc="lower right")
        axes[row][2].grid(True, alpha=0.25)
        axes[row][3].set_title("(d) Table 2 material: spin ratio along the shear", fontsize=10)
        axes[row][3].set_xlabel("εa (%)")
        axes[row][3].set_ylabel("rms|ω|·r̄ / rms|v|")
        axes[row][3].set_yscale("log")
        axes[row][3].grid(True, which="both", alpha=0.25)

    handles = [mlines.Line2D([], [], color=COLOURS[m], linewidth=2, label=material_label(m)) for m in MATERIALS]
    handles += [mlines.Line2D([], [], color="0.2", marker=s["marker"], linestyle=s["linestyle"],
                              fillstyle=s["fillstyle"], label=s["label"]) for s in METHOD_STYLE.values()]
    handles.append(mlines.Line2D([], [], color="0.2", marker="x", linestyle="none", label="run stopped: kDiverged"))
    fig.suptitle("Time step: where it fails. Ec = 2e5 kPa, φc = 25°, ηr = 0.22, Pc = 200 kPa; the ratio on the x axis "
                 "is the step used over the eq. 20 bound of the same state", y=0.995, fontsize=11)
    fig.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.975), ncol=9, fontsize=9, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 0.945))
    os.makedirs(os.path.dirname(args.figure), exist_ok=True)
    fig.savefig(args.figure, dpi=90)
    print("wrote " + os.path.relpath(args.figure, ROOT))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--binary", default=BINARY, help="the timestep_study executable (default: %(default)s)")
    p.add_argument("--n", type=int, default=500, help="spheres per sample")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--eps-a-pct", type=float, default=3.0, help="axial strain of each shear (%%)")
    p.add_argument("--inertia", default="1e-2,1e-3",
                   help="comma-separated inertia numbers of the shear; the first one is the main study")
    p.add_argument("--out", default=OUT)
    p.add_argument("--figure", default=FIGURE)
    p.add_argument("--plot-only", action="store_true", help="draw from the CSV files already written")
    args = p.parse_args()
    inertias = [s.strip() for s in args.inertia.split(",") if s.strip()]
    studies = [(i, study_dir(args.out, i, k == 0)) for k, i in enumerate(inertias)]
    if not args.plot_only:
        if not os.access(args.binary, os.X_OK):
            sys.exit(f"{args.binary} not found: build it first (ninja -C build timestep_study)")
        total = sum(run_study(args, i, d) for i, d in studies)
        print(f"study wall time: {total:.1f} s")
    draw(args, studies)


if __name__ == "__main__":
    main()
