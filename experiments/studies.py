#!/usr/bin/env python3
"""The paper's parametric studies (Aboul Hosn et al. 2017, §3), run with grainfit's `dem`.

Each study writes one scene per case into experiments/results/<study>/cases/, runs them in
parallel (one core each), collects the summaries into experiments/results/<study>/summary.csv
and draws experiments/figures/<study>*.png.

    /usr/bin/python3 experiments/studies.py fig2 [--n 1000] [--inertia 1e-3] [--seeds 1] [--jobs 2]

Needs Debian's python3-numpy, python3-matplotlib and python3-h5py (scripts/deps.sh installs
them), which belong to /usr/bin/python3.
"""
import argparse
import concurrent.futures as cf
import csv
import itertools
import json
import os
import subprocess
import sys
import time

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEM = os.path.join(ROOT, "build", "core", "dem")

# Table 1 of the paper (Pc, Ec, αs, φc, αr, ηr); σA only during compaction.
CASE = {"Pc_kPa": 80, "Ec_kPa": 3e5, "alpha_s": 0.8, "phi_c_deg": 30, "alpha_r": 1.25, "eta_r": 0.1}


def scene(name, out_dir, args, seed, material=None, preparation=None, path=None, Pc_kPa=None):
    m = {k: CASE[k] for k in ("Ec_kPa", "alpha_s", "phi_c_deg", "alpha_r", "eta_r")}
    m.update(material or {})
    p = {"kind": "drained", "inertia_number": args.inertia, "eps_a_max_pct": 30}
    p.update(path or {})
    s = {
        "sample": {"n_particles": args.n, "radius_range_m": [0.014, 0.026], "density_kg_m3": 2650, "seed": seed},
        "material": m,
        "Pc_kPa": Pc_kPa or CASE["Pc_kPa"],
        "path": p,
        "output": os.path.join(out_dir, name),
    }
    if preparation:
        s["preparation"] = preparation
    return s


def run_case(item):
    name, sc, cases_dir = item
    f = os.path.join(cases_dir, name + ".json")
    with open(f, "w") as fh:
        json.dump(sc, fh, indent=1)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t0 = time.time()
    r = subprocess.run([DEM, "run", f, "--quiet", "--threads", "1"], capture_output=True, text=True, env=env)
    wall = time.time() - t0
    row = {"case": name, "status": r.returncode, "wall_s": round(wall, 2)}
    if r.returncode == 0:
        with h5py.File(os.path.join(sc["output"], "history.h5"), "r") as h:
            for k, v in h["metadata"].attrs.items():
                if isinstance(v, (float, int)) or getattr(v, "shape", None) == ():
                    try:
                        row[k] = float(v)
                    except (TypeError, ValueError):
                        pass
    else:
        row["error"] = (r.stderr or r.stdout).strip().splitlines()[-1:]
    return row


def history(sc):
    with h5py.File(os.path.join(sc["output"], "history.h5"), "r") as h:
        g = h["history"]
        return {k: g[k][()] for k in g.keys()}


def run_all(study, cases, args):
    base = os.path.join(ROOT, "experiments", "results", study)
    cases_dir = os.path.join(base, "cases")
    os.makedirs(cases_dir, exist_ok=True)
    items = [(name, sc, cases_dir) for name, sc in cases]
    rows = []
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        for row in ex.map(run_case, items):
            print(f"  {study}: {row['case']}: status {row['status']}, {row['wall_s']} s", flush=True)
            rows.append(row)
    keys = sorted({k for r in rows for k in r})
    with open(os.path.join(base, "summary.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    return rows


def out_dir(study):
    d = os.path.join(ROOT, "out", "studies", study)
    os.makedirs(d, exist_ok=True)
    return d


def figure_path(name):
    d = os.path.join(ROOT, "experiments", "figures")
    os.makedirs(d, exist_ok=True)
    return os.path.join(d, name + ".png")


def grouped(rows, key_fn):
    g = {}
    for r in rows:
        if r["status"] == 0:
            g.setdefault(key_fn(r["case"]), []).append(r)
    return g


def mean_sd(values):
    n = len(values)
    m = sum(values) / n
    sd = (sum((v - m) ** 2 for v in values) / (n - 1)) ** 0.5 if n > 1 else 0.0
    return m, sd


# --- studies ---------------------------------------------------------------------------------

def fig1(args):
    """φp against κ = Ec/(2Pc), case 1 (no rolling resistance), scatter over seeds."""
    kappas = [50, 500, 5e3, 5e4, 5e5]
    od = out_dir("fig1")
    cases = [(f"kappa{k:g}_s{s}", scene(f"kappa{k:g}_s{s}", od, args, s,
                                        material={"Ec_kPa": 2 * k * CASE["Pc_kPa"], "alpha_r": 0, "eta_r": 0}))
             for k in kappas for s in range(1, args.seeds + 1)]
    rows = run_all("fig1", cases, args)
    g = grouped(rows, lambda c: float(c.split("_")[0][5:]))
    ks = sorted(g)
    stats = [mean_sd([r["phi_peak_deg"] for r in g[k]]) for k in ks]
    plt.figure(figsize=(6, 4))
    plt.errorbar(ks, [s[0] for s in stats], yerr=[s[1] for s in stats], marker="o", capsize=3)
    plt.xscale("log")
    plt.xlabel("κ = Ec / (2 Pc)")
    plt.ylabel("φp [°]")
    plt.title(f"Fig. 1: peak friction vs contact stiffness (N={args.n}, {args.seeds} seeds)")
    plt.grid(alpha=0.3)
    plt.tight_layout()
    plt.savefig(figure_path("fig1"), dpi=110)


def seeded(name, od, args, **kw):
    """One case per seed: (name_s<seed>, scene)."""
    return [(f"{name}_s{sd}", scene(f"{name}_s{sd}", od, args, sd, **kw)) for sd in range(1, args.seeds + 1)]


def angle_stats(rows, key_fn):
    """{key: (φp mean, φp sd, φ0 mean, φ0 sd, count)} over the seeds of each case."""
    out = {}
    for k, g in grouped(rows, lambda c: key_fn(c.rsplit("_s", 1)[0])).items():
        pm, ps = mean_sd([r["phi_peak_deg"] for r in g])
        rm, rs = mean_sd([r["phi_residual_deg"] for r in g])
        out[k] = (pm, ps, rm, rs, len(g))
    return out


def print_stats(stats, label):
    for k in sorted(stats):
        pm, ps, rm, rs, n = stats[k]
        print(f"    {label} = {k}: φp {pm:.2f} ± {ps:.2f}, φ0 {rm:.2f} ± {rs:.2f} ({n} seeds)")


def fig2(args):
    """φp and φ0 against αr for several ηr (case 2): the plateau for αr ≥ 1.25."""
    alphas = [0.025, 0.25, 0.75, 1.25, 2.5]
    etas = [0.05, 0.1, 0.3, 0.5]
    od = out_dir("fig2")
    cases = [c for a in alphas for e in etas for c in seeded(f"ar{a:g}_eta{e:g}", od, args, material={"alpha_r": a, "eta_r": e})]
    rows = run_all("fig2", cases, args)
    stats = angle_stats(rows, lambda c: (float(c.split("_")[0][2:]), float(c.split("_")[1][3:])))
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for e in etas:
        pts = sorted((a, v) for (a, ee), v in stats.items() if ee == e)
        for i, (a_, lab) in enumerate(zip(ax, ["φp [°]", "φ0 [°]"])):
            a_.errorbar([p[0] for p in pts], [p[1][2 * i] for p in pts], yerr=[p[1][2 * i + 1] for p in pts],
                        fmt="o-", capsize=3, label=f"ηr = {e:g}")
    for a, lab in zip(ax, ["φp [°]", "φ0 [°]"]):
        a.set_xscale("log")
        a.set_xlabel("αr")
        a.set_ylabel(lab)
        a.grid(alpha=0.3)
        a.legend()
    fig.suptitle(f"Fig. 2: friction angles vs rolling stiffness (case 2, N={args.n}, I={args.inertia:g}, "
                 f"{args.seeds} seeds, ± sd)")
    fig.tight_layout()
    fig.savefig(figure_path("fig2"), dpi=110)
    print_stats(stats, "(αr, ηr)")


def sweep_figure(study, cases, rows, key_fn, label, xlabel, title, png):
    """Curves of seed 1 (q/p and porosity against εa) and φp, φ0 (mean ± sd over seeds)
    against the swept parameter."""
    fig, ax = plt.subplots(1, 3, figsize=(15, 4))
    for name, sc in cases:
        if not name.endswith("_s1") or not os.path.exists(os.path.join(sc["output"], "history.h5")):
            continue
        h = history(sc)
        lab = f"{label} = {key_fn(name.rsplit('_s', 1)[0]):g}"
        ax[0].plot(h["eps_a_pct"], h["q_kPa"] / h["p_kPa"], label=lab)
        ax[1].plot(h["eps_a_pct"], h["porosity"], label=lab)
    stats = angle_stats(rows, key_fn)
    ks = sorted(stats)
    ax[2].errorbar(ks, [stats[k][0] for k in ks], yerr=[stats[k][1] for k in ks], fmt="o-", capsize=3, label="φp")
    ax[2].errorbar(ks, [stats[k][2] for k in ks], yerr=[stats[k][3] for k in ks], fmt="s-", capsize=3, label="φ0")
    for a, (xl, yl) in zip(ax, [("εa [%]", "q/p"), ("εa [%]", "porosity"), (xlabel, "[°]")]):
        a.set_xlabel(xl)
        a.set_ylabel(yl)
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(figure_path(png), dpi=110)
    print_stats(stats, label)
    # Dilation after the largest contraction, εv,max − εv(end): how far each sample dilates
    # once it has stopped contracting (Fig. 3b's trend, for samples that contract first).
    dil = {}
    for name, sc in cases:
        if os.path.exists(os.path.join(sc["output"], "history.h5")):
            ev = history(sc)["eps_v_pct"]
            dil.setdefault(key_fn(name.rsplit("_s", 1)[0]), []).append(float(ev.max() - ev[-1]))
    for k in sorted(dil):
        m, sd = mean_sd(dil[k])
        print(f"    {label} = {k:g}: dilation after the largest contraction {m:.2f} ± {sd:.2f} % ({len(dil[k])} seeds)")


def fig3(args):
    """q/p and porosity against εa for several ηr ≤ 1 (Fig. 3), φp and φ0 against ηr (Fig. 4)."""
    etas = [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0]
    od = out_dir("fig3")
    cases = [c for e in etas for c in seeded(f"eta{e:g}", od, args, material={"eta_r": e})]
    rows = run_all("fig3", cases, args)
    sweep_figure("fig3", cases, rows, lambda c: float(c[3:]), "ηr", "ηr",
                 f"Figs. 3-4: rolling friction ηr (case 2, αr = 1.25, N={args.n}, I={args.inertia:g}, {args.seeds} seeds)",
                 "fig3_4")


def fig5(args):
    """The same for φc from 5° to 40° (case 3): φ0 insensitive above ~15°."""
    phis = [5, 10, 15, 20, 30, 40]
    od = out_dir("fig5")
    cases = [c for p in phis for c in seeded(f"phic{p}", od, args, material={"phi_c_deg": p})]
    rows = run_all("fig5", cases, args)
    sweep_figure("fig5", cases, rows, lambda c: float(c[4:]), "φc", "φc [°]",
                 f"Fig. 5: contact friction φc (case 3, ηr = 0.1, N={args.n}, I={args.inertia:g}, {args.seeds} seeds)",
                 "fig5")


# Table 1, case 4 (the preparation studies, Figs. 6-8): αs = 0.2, αr = 5, ηr = 0.1.
CASE4 = {"alpha_s": 0.2, "alpha_r": 5, "eta_r": 0.1}


def fig7(args):
    """Porosity after preparation against σA/Pc and φc,comp (Fig. 7), the triaxial responses
    from those densities (Fig. 8), including the collapse above σA/Pc ≈ 1, and the loosest and
    densest states each method reaches (issue 6, "where methods fail"). Seed 1 runs the full
    triaxial test; the other seeds stop after 0.1 % of shear (their preparation is all we use)."""
    ratios = [0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5]
    comps = [0, 2, 5, 10, 20]
    od = out_dir("fig7")

    def case(name, seed, prep):
        path = {} if seed == 1 else {"eps_a_max_pct": 0.1}
        return (f"{name}_s{seed}", scene(f"{name}_s{seed}", od, args, seed, material=CASE4, preparation=prep, path=path))

    seeds = range(1, args.seeds + 1)
    cases = [case(f"sA{r:g}", s, {"sigmaA_kPa": r * CASE["Pc_kPa"]}) for r in ratios for s in seeds]
    cases += [case(f"phicomp{p:g}", s, {"phi_c_comp_deg": p}) for p in comps for s in seeds]
    rows = run_all("fig7", cases, args)
    g = grouped(rows, lambda c: c.rsplit("_s", 1)[0])
    stat = {k: {q: mean_sd([r[q] for r in v]) for q in ("porosity_after_compaction", "n0")} for k, v in g.items()}
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    xs = [r for r in ratios if f"sA{r:g}" in stat]
    for q, lab, m in (("porosity_after_compaction", "after compaction", "o-"), ("n0", "after adhesion removal (n0)", "s-")):
        ax[0, 0].errorbar(xs, [stat[f"sA{r:g}"][q][0] for r in xs], yerr=[stat[f"sA{r:g}"][q][1] for r in xs],
                          fmt=m, capsize=3, label=lab)
    ax[0, 0].set_xlabel("σA / Pc")
    ax[0, 0].set_ylabel("porosity")
    pts = [(p, f"phicomp{p:g}") for p in comps] + [(CASE["phi_c_deg"], "sA0")]  # no lubrication: φc,comp = φc
    pts = [(x, k) for x, k in pts if k in stat]
    ax[0, 1].errorbar([x for x, _ in pts], [stat[k]["n0"][0] for _, k in pts], yerr=[stat[k]["n0"][1] for _, k in pts],
                      fmt="o-", capsize=3)
    ax[0, 1].set_xlabel("φc,comp [°]")
    ax[0, 1].set_ylabel("n0")
    for name, sc in cases:
        if not name.endswith("_s1") or not os.path.exists(os.path.join(sc["output"], "history.h5")):
            continue
        h = history(sc)
        ax[1, 0].plot(h["eps_a_pct"], h["q_kPa"], label=name[:-3])
        ax[1, 1].plot(h["eps_a_pct"], h["porosity"], label=name[:-3])
    ax[1, 0].set_ylabel("q [kPa]")
    ax[1, 1].set_ylabel("porosity")
    for a in ax.flat:
        a.grid(alpha=0.3)
    for a in ax[1]:
        a.set_xlabel("εa [%]")
        a.legend(fontsize=6, ncol=2)
    ax[0, 0].legend()
    fig.suptitle(f"Figs. 7-8: preparation with adhesion or lubrication (case 4, Pc = 80 kPa, N={args.n}, "
                 f"{args.seeds} seeds)")
    fig.tight_layout()
    fig.savefig(figure_path("fig7_8"), dpi=110)
    print("  preparation states (mean ± sd over seeds):")
    for k in sorted(stat, key=lambda k: stat[k]["n0"][0]):
        print(f"    {k:>10}: n after compaction {stat[k]['porosity_after_compaction'][0]:.4f} ± "
              f"{stat[k]['porosity_after_compaction'][1]:.4f}, n0 {stat[k]['n0'][0]:.4f} ± {stat[k]['n0'][1]:.4f}")


def fig6(args):
    """The three steps of the preparation (§3.3): cloud, compaction with adhesion, removal of
    the adhesion and new equilibrium — porosity and unbalanced force against steps."""
    od = out_dir("fig6")
    cases = [("sA1", scene("sA1", od, args, 1, material=CASE4, preparation={"sigmaA_kPa": CASE["Pc_kPa"]},
                           path={"eps_a_max_pct": 1}))]
    run_all("fig6", cases, args)
    with h5py.File(os.path.join(cases[0][1]["output"], "history.h5"), "r") as h:
        g = h["preparation"]
        stage, step, n, uf = g["stage"][()], g["step"][()], g["porosity"][()], g["unbalanced_force"][()]
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for k, lab in ((0, "compaction with σA = Pc"), (1, "adhesion removed")):
        m = stage == k
        ax[0].plot(step[m], n[m], ".-", label=lab)
        ax[1].semilogy(step[m], uf[m], ".-", label=lab)
    ax[1].axhline(1e-3, color="k", lw=0.8, ls="--", label="Uf = 1e-3")
    ax[0].set_ylabel("porosity")
    ax[1].set_ylabel("Uf")
    ax[1].set_xlabel("step")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend()
    fig.suptitle(f"Fig. 6: preparation steps (case 4, Pc = 80 kPa, N={args.n})")
    fig.tight_layout()
    fig.savefig(figure_path("fig6"), dpi=110)


STUDIES = {"fig1": fig1, "fig2": fig2, "fig3": fig3, "fig5": fig5, "fig6": fig6, "fig7": fig7}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("study", choices=sorted(STUDIES) + ["all"])
    ap.add_argument("--n", type=int, default=1000, help="particles per sample (the paper: 10,000)")
    ap.add_argument("--inertia", type=float, default=1e-3, help="inertia number (the paper: 1.65e-4)")
    ap.add_argument("--seeds", type=int, default=3, help="sample seeds where a study shows scatter")
    ap.add_argument("--jobs", type=int, default=2, help="cases run at once")
    args = ap.parse_args()
    if not os.path.exists(DEM):
        sys.exit(f"{DEM} not found: build first (bash scripts/build.sh)")
    for name in (sorted(STUDIES) if args.study == "all" else [args.study]):
        print(f"{name}: N = {args.n}, I = {args.inertia:g}", flush=True)
        STUDIES[name](args)


if __name__ == "__main__":
    main()
