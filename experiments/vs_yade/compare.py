#!/usr/bin/env python3
"""grainfit against YADE: the same periodic drained triaxial scenes in both codes, over several
seeds, and the step cost of both on the same packings (issue 5).

    /usr/bin/python3 experiments/vs_yade/compare.py [--n 1000] [--seeds 3] [--inertia 1e-3]
        [--jobs 2] [--bench-n 1000,2000,10000] [--skip-scenes] [--skip-bench] [--report-only]
        [--no-cross] [--scenes case2,table2] [--results DIR]

Runs finished earlier (their output exists) are not rerun, so an interrupted comparison resumes.
Writes experiments/vs_yade/results/{runs.csv,bench.csv,report.md,*.png}. Needs `yade` (Debian
package, run.sh installs it) and grainfit built (build/core/dem, build/experiments/bench_step).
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

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
DEM = os.path.join(ROOT, "build", "core", "dem")
BENCH = os.path.join(ROOT, "build", "experiments", "bench_step")
RESULTS = os.path.join(HERE, "results")
OUT = os.path.join(ROOT, "out", "vs_yade")

# (a) Table 1 case 2/3 of the paper, no adhesion; (b) Table 2 with σA = Pc during compaction;
SCENES = {
    "case2": {"Pc_kPa": 80, "Ec_kPa": 3e5, "alpha_s": 0.8, "phi_c_deg": 30, "alpha_r": 1.25, "eta_r": 0.1,
              "sigmaA_kPa": 0},
    "table2": {"Pc_kPa": 200, "Ec_kPa": 2e5, "alpha_s": 0.2, "phi_c_deg": 25, "alpha_r": 7.5, "eta_r": 0.22,
               "sigmaA_kPa": 200},
    # (c) Table 2's material prepared dense, as the twin's dense companions were: lubricated
    # compaction (φc,comp = 5°, no adhesion), friction back to 25° for the shear.
    "dense": {"Pc_kPa": 200, "Ec_kPa": 2e5, "alpha_s": 0.2, "phi_c_deg": 25, "alpha_r": 7.5, "eta_r": 0.22,
              "sigmaA_kPa": 0, "phi_c_comp_deg": 5},
}
# The preparation protocol both codes follow (grainfit's defaults, spelled out).
PROTOCOL = {"cloud_solid_fraction": 0.25, "fast_inertia": 1e-2, "slow_inertia": 1e-3, "damping_comp": 0.2,
            "stress_tol": 1e-3, "uf_tol": 1e-3, "release_min_steps": 2000, "dt_safety": 0.8}
RADII = (0.014, 0.026)
DENSITY = 2650
RESIDUAL_FROM_PCT = 25
EPS_CHECK = (5, 10, 20, 30)


def grainfit_scene(sc, seed, n, inertia, out):
    return {
        "sample": {"n_particles": n, "radius_range_m": list(RADII), "density_kg_m3": DENSITY, "seed": seed,
                   "cloud_solid_fraction": PROTOCOL["cloud_solid_fraction"]},
        "material": {k: sc[k] for k in ("Ec_kPa", "alpha_s", "phi_c_deg", "alpha_r", "eta_r")},
        "Pc_kPa": sc["Pc_kPa"],
        "preparation": {"sigmaA_kPa": sc["sigmaA_kPa"], "damping": PROTOCOL["damping_comp"],
                        "fast_inertia_number": PROTOCOL["fast_inertia"], "slow_inertia_number": PROTOCOL["slow_inertia"],
                        "stress_tolerance": PROTOCOL["stress_tol"], "uf_tolerance": PROTOCOL["uf_tol"],
                        **({"phi_c_comp_deg": sc["phi_c_comp_deg"]} if "phi_c_comp_deg" in sc else {})},
        "numerics": {"dt_safety": PROTOCOL["dt_safety"]},
        "path": {"kind": "drained", "inertia_number": inertia, "eps_a_max_pct": 30, "record_every_pct": 0.1},
        "output": out,
    }


def yade_config(sc, seed, n, inertia):
    c = {"N": n, "rmin": RADII[0], "rmax": RADII[1], "density": DENSITY, "Pc": 1e3 * sc["Pc_kPa"],
         "Ec": 1e3 * sc["Ec_kPa"], "alpha_s": sc["alpha_s"], "phi_c": sc["phi_c_deg"], "alpha_r": sc["alpha_r"],
         "eta_r": sc["eta_r"], "sigma_A": 1e3 * sc["sigmaA_kPa"], "seed": seed, "inertia": inertia, "eps_max": 0.30,
         "record_every": 1e-3}
    if "phi_c_comp_deg" in sc:
        c["phi_c_comp"] = sc["phi_c_comp_deg"]
    c.update(PROTOCOL)
    return c


def run_logged(cmd, log, env=None):
    """Runs cmd with output to log; returns (exit code, wall s, CPU s of the child)."""
    t0 = time.time()
    with open(log, "w") as fh:
        p = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env)
        _, status, usage = os.wait4(p.pid, 0)
    return os.waitstatus_to_exitcode(status), time.time() - t0, usage.ru_utime + usage.ru_stime


def export_prepared(history_h5, txt):
    """grainfit's prepared packing (/packing_prepared of history.h5) as text for yade_scene.py."""
    with h5py.File(history_h5, "r") as h:
        g = h["packing_prepared"]
        x, r, L = g["particles/position"][()], g["particles/radius"][()], g["cell/length"][()]
    with open(txt, "w") as fh:
        fh.write("# grainfit packing after preparation: cell lengths, then x y z r (m)\n")
        fh.write("%.17g %.17g %.17g\n" % tuple(L))
        for p, rad in zip(x, r):
            fh.write("%.17g %.17g %.17g %.17g\n" % (p[0], p[1], p[2], rad))


def case_name(code, name, seed, args):
    threads = "" if args.threads == 1 else f"_t{args.threads}"
    return f"{code}_{name}_n{args.n}_I{args.inertia:g}_s{seed}{threads}"


# "cross": YADE shears the packing that grainfit prepared (same seed), so that a difference in
# the shear response can be told apart from a difference in the preparation.
CODES = ("grainfit", "yade", "cross")


def run_case(item):
    code, name, seed, args = item
    sc = SCENES[name]
    case = case_name(code, name, seed, args)
    out = os.path.join(OUT, case)
    done = os.path.join(out, "history.h5" if code == "grainfit" else "log.json")
    if os.path.exists(done):
        return case, "cached", 0.0
    os.makedirs(out, exist_ok=True)
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads))
    if code == "grainfit":
        f = os.path.join(out, "scene.json")
        with open(f, "w") as fh:
            json.dump(grainfit_scene(sc, seed, args.n, args.inertia, out), fh, indent=1)
        rc, wall, _ = run_logged([DEM, "run", f, "--threads", str(args.threads)], os.path.join(out, "run.log"), env)
    else:
        f = os.path.join(out, "case.json")
        cfg = yade_config(sc, seed, args.n, args.inertia)
        if code == "cross":
            source = os.path.join(OUT, case_name("grainfit", name, seed, args), "history.h5")
            if not os.path.exists(source):
                return case, "no grainfit packing", 0.0
            cfg["packing_txt"] = os.path.join(out, "packing_prepared.txt")
            export_prepared(source, cfg["packing_txt"])
        with open(f, "w") as fh:
            json.dump(cfg, fh, indent=1)
        env.update(CFG=f, OUT=out)
        rc, wall, _ = run_logged(["yade", f"-j{args.threads}", "-n", "-x", os.path.join(HERE, "yade_scene.py")],
                                 os.path.join(out, "run.log"), env)
        if rc == 0 and not os.path.exists(done):
            rc = 1
    return case, rc, wall


# --- reading results (one definition of every metric for both codes) ------------------------

def metrics(curve):
    e, q, ev = curve["eps_a_pct"], curve["q_kPa"], curve["eps_v_pct"]
    s1, s3 = curve["sigma1_kPa"], curve["sigma3_kPa"]
    ratio = (s1 - s3) / (s1 + s3)
    k = int(np.argmax(ratio))
    w = e >= RESIDUAL_FROM_PCT
    phi0 = math.degrees(math.asin((s1[w].mean() - s3[w].mean()) / (s1[w].mean() + s3[w].mean())))
    m = {"phi_peak_deg": math.degrees(math.asin(ratio[k])), "eps_a_peak_pct": float(e[k]), "phi_residual_deg": phi0,
         "q_peak_kPa": float(q.max())}
    for x in EPS_CHECK:
        m[f"eps_v_{x}_pct"] = float(np.interp(x, e, ev))
    return m


def read_grainfit(out):
    with h5py.File(os.path.join(out, "history.h5"), "r") as h:
        g = h["history"]
        curve = {k: g[k][()] for k in ("eps_a_pct", "eps_v_pct", "q_kPa", "p_kPa", "sigma1_kPa", "sigma3_kPa",
                                       "coordination", "porosity")}
        a = h["metadata"].attrs
        row = {"n_after_compaction": float(a["porosity_after_compaction"]), "n0": float(a["n0"]),
               "wall_s": float(a["wall_time_s"]), "shear_wall_s": float(a["path_wall_s"]),
               "shear_steps": float(a["path_steps"]),
               "prep_steps": float(a["compaction_steps"]) + float(a["release_steps"])}
    row["coordination0"] = float(curve["coordination"][0])
    return row, curve


def read_yade(out):
    log = json.load(open(os.path.join(out, "log.json")))
    data = np.genfromtxt(os.path.join(out, "curve.csv"), delimiter=",", names=True)
    curve = {k: data[k] for k in data.dtype.names}
    st = {s["name"]: s for s in log["stages"]}
    prep = [st[k]["steps"] for k in ("compaction", "release") if k in st]  # none for a cross run
    row = {"n_after_compaction": log["n_after_compaction"], "n0": log["n0"], "wall_s": log["total_wall_s"],
           "shear_wall_s": st["shear"]["wall_s"], "shear_steps": st["shear"]["steps"],
           "prep_steps": sum(prep), "coordination0": log["coordination0"]}
    return row, curve


def collect(args):
    rows, curves = [], {}
    for name in SCENES:
        for code in CODES:
            for seed in range(1, args.seeds + 1):
                case = case_name(code, name, seed, args)
                out = os.path.join(OUT, case)
                try:
                    row, curve = (read_grainfit if code == "grainfit" else read_yade)(out)
                except (OSError, KeyError, ValueError) as e:
                    print(f"  {case}: no result ({e})", file=sys.stderr)
                    continue
                row.update(metrics(curve), code=code, scene=name, seed=seed, case=case)
                row["shear_ns_per_particle_step"] = 1e9 * row["shear_wall_s"] / (row["shear_steps"] * args.n)
                rows.append(row)
                curves[case] = curve
    return rows, curves


# --- the twin's compaction rate ------------------------------------------------------------

# data/table2-twin/README.md (YADE 2023.02a, N = 2,000, Pc = 200 kPa, σA = 200 kPa, compaction
# with PeriTriaxController at maxStrainRate 0.1 /s): porosity after compaction and after release.
TWIN_YADE = {1: (0.4954, 0.4464), 2: (0.4900, 0.4572)}
TWIN_RATE_PER_S = 0.1


def twin_protocol(args):
    """grainfit's preparation of the twin's 200 kPa samples, at the twin's fixed compaction rate
    and at grainfit's default two-rate protocol: which one reproduces the twin's n0?"""
    sc = SCENES["table2"]
    d_mean, pc = sum(RADII), 1e3 * sc["Pc_kPa"]
    inertia = TWIN_RATE_PER_S * d_mean * math.sqrt(DENSITY / pc)  # I = ε̇·d̄·sqrt(ρ/Pc)
    items = []
    for seed in TWIN_YADE:
        for label, prep in (("twin rate 0.1/s", {"fast_inertia_number": inertia, "slow_inertia_number": inertia}),
                            ("grainfit default", {})):
            out = os.path.join(OUT, f"twin_protocol_{'slow' if prep else 'default'}_s{seed}")
            s = grainfit_scene(sc, seed, 2000, 1e-3, out)
            s["preparation"] = {"sigmaA_kPa": sc["sigmaA_kPa"], **prep}  # everything else at grainfit's defaults
            s["path"]["eps_a_max_pct"] = 0.1  # the preparation is what is compared
            items.append((label, seed, s, out))

    def run(item):
        label, seed, s, out = item
        if not os.path.exists(os.path.join(out, "history.h5")):
            os.makedirs(out, exist_ok=True)
            with open(os.path.join(out, "scene.json"), "w") as fh:
                json.dump(s, fh, indent=1)
            run_logged([DEM, "run", os.path.join(out, "scene.json"), "--threads", "1"], os.path.join(out, "run.log"),
                       dict(os.environ, OMP_NUM_THREADS="1"))
        with h5py.File(os.path.join(out, "history.h5"), "r") as h:
            a = h["metadata"].attrs
            return {"protocol": label, "seed": seed, "n_after_compaction": float(a["porosity_after_compaction"]),
                    "n0": float(a["n0"]), "compaction_steps": float(a["compaction_steps"])}

    with cf.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        rows = list(ex.map(run, items))
    write_csv(os.path.join(RESULTS, "twin_protocol.csv"), rows)
    return rows


def twin_table(rows):
    lines = ["| seed | grainfit, twin rate 0.1 /s: n after compaction → n0 | grainfit, default protocol | "
             "YADE twin (data/table2-twin/README.md) |", "|---|---|---|---|"]
    for seed, (yc, y0) in TWIN_YADE.items():
        cell = {}
        for r in rows:
            if int(r["seed"]) == seed:
                cell[r["protocol"]] = f"{r['n_after_compaction']:.4f} → {r['n0']:.4f} ({int(r['compaction_steps'])} steps)"
        lines.append(f"| {seed} | {cell.get('twin rate 0.1/s', '')} | {cell.get('grainfit default', '')} | "
                     f"{yc:.4f} → {y0:.4f} |")
    return "\n".join(lines)


# --- speed ---------------------------------------------------------------------------------

def bench(args):
    pk = os.path.join(OUT, "bench_packings")
    os.makedirs(pk, exist_ok=True)
    rows = []
    env = dict(os.environ)
    log = os.path.join(OUT, "bench_grainfit.log")
    rc, _, _ = run_logged([BENCH, "--n", args.bench_n, "--threads", "1,2", "--steps", "1000", "--repeats", "5",
                           "--export", pk], log, env)
    if rc != 0:
        sys.exit(f"bench_step failed, see {log}")
    for line in open(log):
        f = line.split()
        if len(f) >= 7 and f[0].isdigit():  # N threads ns/p-step min wall contacts/N ...
            rows.append({"code": "grainfit", "N": int(f[0]), "threads": int(f[1]), "ns_per_particle_step": float(f[2]),
                         "contacts_per_particle": float(f[5])})
    for n in map(int, args.bench_n.split(",")):
        for t in (1, 2):
            steps = str(max(100, int(3e6 / n)))
            ylog = os.path.join(OUT, f"bench_yade_{n}_{t}.log")
            env = dict(os.environ, PACKING=os.path.join(pk, f"packing_{n}.txt"), STEPS=steps, REPEATS="3")
            rc, _, _ = run_logged(["yade", f"-j{t}", "-n", "-x", os.path.join(HERE, "yade_bench.py")], ylog, env)
            for line in open(ylog):
                if line.startswith("BENCH "):
                    r = json.loads(line[6:])
                    rows.append({"code": "yade", "N": r["N"], "threads": t, "ns_per_particle_step": r["ns_per_particle_step"],
                                 "contacts_per_particle": r["contacts_per_particle"]})
            print(f"  yade N={n} threads={t}: rc {rc}", flush=True)
    write_csv(os.path.join(RESULTS, "bench.csv"), rows)
    return rows


def write_csv(path, rows):
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def read_csv(path):
    out = []
    for r in csv.DictReader(open(path)):
        out.append({k: (v if k in ("code", "scene", "case") else float(v)) for k, v in r.items()})
    return out


# --- report --------------------------------------------------------------------------------

QUANTITIES = [("n_after_compaction", "n after compaction", 4), ("n0", "n0 (after release)", 4),
              ("coordination0", "coordination at the start of shear", 2), ("phi_peak_deg", "φp (°)", 2),
              ("phi_residual_deg", "φ0 (°), εa > 25 %", 2)] + \
             [(f"eps_v_{x}_pct", f"εv at {x} % (%)", 2) for x in EPS_CHECK] + \
             [("wall_s", "wall time, whole test (s)", 0), ("shear_ns_per_particle_step", "shear: ns per particle-step", 0)]


def mean_sd(v):
    v = np.asarray(v, float)
    return v.mean(), (v.std(ddof=1) if len(v) > 1 else 0.0)


def compare_cell(a, b, dec, key):
    """'difference | beyond scatter?' of the means of a and b (two-sample, 2 standard errors)."""
    (am, asd), (bm, bsd) = mean_sd(a), mean_sd(b)
    if key in ("wall_s", "shear_ns_per_particle_step"):
        return f"{am - bm:+.{dec}f} | {bm / am:.1f}× |"
    if min(len(a), len(b)) < 2:
        return f"{am - bm:+.{dec}f} | n/a (one seed) |"
    se = math.sqrt(asd ** 2 / len(a) + bsd ** 2 / len(b))
    return f"{am - bm:+.{dec}f} | {'**yes**' if abs(am - bm) > 2 * se else 'no'} (2·se = {2 * se:.{dec}f}) |"


PREPARATION_KEYS = ("n_after_compaction", "n0", "coordination0")


def agreement_table(rows, scene):
    """grainfit against YADE (each from its own preparation), and against YADE shearing
    grainfit's prepared packings (the cross runs: same packing, the shear alone compared)."""
    lines = ["| quantity | grainfit (mean ± sd) | YADE (mean ± sd) | grainfit − YADE | beyond scatter? "
             "| YADE on grainfit's packings | grainfit − that | beyond scatter? |",
             "|---|---|---|---|---|---|---|---|"]
    for key, label, dec in QUANTITIES:
        v = {c: [r[key] for r in rows if r["scene"] == scene and r["code"] == c] for c in CODES}
        if not v["grainfit"] or not v["yade"]:
            continue
        fmt = lambda x: "%.*f ± %.*f" % (dec, mean_sd(x)[0], dec, mean_sd(x)[1])
        line = f"| {label} | {fmt(v['grainfit'])} | {fmt(v['yade'])} | {compare_cell(v['grainfit'], v['yade'], dec, key)}"
        if v["cross"] and key not in PREPARATION_KEYS and key != "wall_s":
            line += f" {fmt(v['cross'])} | {compare_cell(v['grainfit'], v['cross'], dec, key)}"
        else:
            line += " | | |"
        lines.append(line)
    return "\n".join(lines)


def plot_curves(rows, curves, scene, path):
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    for r in rows:
        if r["scene"] != scene:
            continue
        c = curves[r["case"]]
        colour = {"grainfit": "C0", "yade": "C3", "cross": "C2"}[r["code"]]
        lab = {"grainfit": "grainfit", "yade": "YADE", "cross": "YADE on grainfit packing"}[r["code"]] + f" s{int(r['seed'])}"
        ax[0].plot(c["eps_a_pct"], c["q_kPa"], color=colour, lw=0.9, alpha=0.8, label=lab)
        ax[1].plot(c["eps_a_pct"], c["eps_v_pct"], color=colour, lw=0.9, alpha=0.8, label=lab)
    ax[0].set_ylabel("q = σ1 − σ3 [kPa]")
    ax[1].set_ylabel("εv [%] (contraction > 0)")
    for a in ax:
        a.set_xlabel("εa [%]")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    sc = SCENES[scene]
    fig.suptitle(f"{scene}: Pc = {sc['Pc_kPa']} kPa, Ec = {sc['Ec_kPa']:g} kPa, αs = {sc['alpha_s']}, φc = {sc['phi_c_deg']}°, "
                 f"αr = {sc['alpha_r']}, ηr = {sc['eta_r']}, σA = {sc['sigmaA_kPa']} kPa \n"
                 "blue: grainfit; red: YADE; green: YADE shearing grainfit's prepared packing", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def bench_table(brows):
    lines = ["| N | threads | grainfit ns/particle-step | YADE ns/particle-step | YADE / grainfit | wall per step, ms (grainfit, YADE) "
             "| contacts/N (grainfit, YADE) |", "|---|---|---|---|---|---|---|"]
    for n in sorted({int(r["N"]) for r in brows}):
        for t in (1, 2):
            g = [r for r in brows if r["code"] == "grainfit" and int(r["N"]) == n and int(r["threads"]) == t]
            y = [r for r in brows if r["code"] == "yade" and int(r["N"]) == n and int(r["threads"]) == t]
            if g and y:
                g, y = g[0], y[0]
                lines.append(f"| {n} | {t} | {g['ns_per_particle_step']:.0f} | {y['ns_per_particle_step']:.0f} | "
                             f"**{y['ns_per_particle_step'] / g['ns_per_particle_step']:.1f}×** | "
                             f"{g['ns_per_particle_step'] * n * 1e-6:.3f}, {y['ns_per_particle_step'] * n * 1e-6:.3f} | "
                             f"{g['contacts_per_particle']:.2f}, {y['contacts_per_particle']:.2f} |")
    return "\n".join(lines)


def report(args, rows, curves, brows, trows):
    md = [f"# grainfit against YADE: results\n",
          f"Generated by `experiments/vs_yade/run.sh` ({time.strftime('%Y-%m-%d %H:%M')}): N = {args.n} spheres, "
          f"{args.seeds} seeds per code, shear at I = {args.inertia:g}, {args.threads} thread(s) per run, {args.jobs} run(s) at once "
          f"(wall times and the scenes' ns per particle-step carry whatever else the machine ran; the step-cost "
          f"table at the end, both codes timed back to back on the same packings, is the cleaner comparison). Protocol: {json.dumps(PROTOCOL)}.\n"]
    for scene in SCENES:
        if not any(r["scene"] == scene for r in rows):
            continue
        png = f"curves_{scene}.png"
        plot_curves(rows, curves, scene, os.path.join(RESULTS, png))
        md += [f"## Scene {scene}\n", f"![{scene}]({png})\n", agreement_table(rows, scene), ""]
    if trows:
        md += ["## The twin's compaction rate (Table 2, σA = Pc = 200 kPa, N = 2,000)\n", twin_table(trows), ""]
    if brows:
        md += ["## Step cost on the same packings (Table 2 model, rolling resistance on, p = 200 kPa)\n",
               bench_table(brows), ""]
    with open(os.path.join(RESULTS, "report.md"), "w") as fh:
        fh.write("\n".join(md) + "\n")
    print("\n".join(md))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--inertia", type=float, default=1e-3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1, choices=(1, 2), help="threads per scene run, in both codes")
    ap.add_argument("--bench-n", default="1000,2000,10000")
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--skip-scenes", action="store_true")
    ap.add_argument("--cross", action=argparse.BooleanOptionalAction, default=True,
                    help="also let YADE shear grainfit's prepared packings (default on)")
    ap.add_argument("--skip-bench", action="store_true")
    ap.add_argument("--skip-twin-protocol", action="store_true", help="do not rerun the twin compaction-rate check")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--results", default=os.path.join(HERE, "results"), help="folder for the report, CSVs and figures")
    args = ap.parse_args()
    global RESULTS
    RESULTS = os.path.abspath(args.results)
    os.makedirs(RESULTS, exist_ok=True)
    for exe in (DEM, BENCH):
        if not os.path.exists(exe):
            sys.exit(f"{exe} not found: build first (bash scripts/build.sh)")
    if not args.report_only and not args.skip_scenes:
        # YADE runs first and longest first, so that both cores stay busy to the end.
        seeds = range(1, args.seeds + 1)
        scenes = args.scenes.split(",")
        # The cross runs need grainfit's packings, so they come last, in a second round.
        rounds = [[(c, n, s, args) for c in ("yade", "grainfit") for n in scenes for s in seeds]]
        if args.cross:
            rounds.append([("cross", n, s, args) for n in scenes for s in seeds])
        for items in rounds:
            with cf.ThreadPoolExecutor(max_workers=args.jobs) as ex:
                for case, rc, wall in ex.map(run_case, items):
                    print(f"  {case}: {rc} ({wall:.0f} s)", flush=True)
    rows, curves = collect(args)
    write_csv(os.path.join(RESULTS, "runs.csv"), rows)
    brows = []
    if not args.report_only and not args.skip_bench:
        brows = bench(args)
    elif os.path.exists(os.path.join(RESULTS, "bench.csv")):
        brows = read_csv(os.path.join(RESULTS, "bench.csv"))
    trows = []
    if not args.report_only and not args.skip_twin_protocol:
        trows = twin_protocol(args)
    elif os.path.exists(os.path.join(RESULTS, "twin_protocol.csv")):
        trows = [dict(r) for r in csv.DictReader(open(os.path.join(RESULTS, "twin_protocol.csv")))]
        for r in trows:
            for k in ("n_after_compaction", "n0", "compaction_steps"):
                r[k] = float(r[k])
    report(args, rows, curves, brows, trows)


if __name__ == "__main__":
    main()
