#!/usr/bin/env python3
"""grainfit (native and portable builds), LAMMPS and YADE per particle-step and per contact-step on
the same packings, in one run (called by run.sh, which says what it does)."""
import argparse
import csv
import json
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def bench_grainfit(binary, n, steps, repeats, cpu, export_dir=None):
    """bench_step pinned to one core: {N: (median wall ns, median cpu ns, contacts/N)}."""
    cmd = ["taskset", "-c", cpu, binary, "--n", ",".join(map(str, n)), "--threads", "1", "--steps", str(steps),
           "--repeats", str(repeats)]
    if export_dir:
        cmd += ["--export", export_dir]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    res = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 8 and f[0].isdigit():
            res[int(f[0])] = (float(f[2]), float(f[7]), float(f[5]))
    return res


def bench_yade(n, steps, repeats, cpu, packings):
    """experiments/vs_yade/yade_bench.py on each exported packing, pinned to the same core:
    {N: (median wall ns per particle-step, contacts/N)}."""
    script = os.path.join(HERE, "..", "vs_yade", "yade_bench.py")
    res = {}
    for k in n:
        env = dict(os.environ, PACKING=os.path.join(packings, "packing_%d.txt" % k), STEPS=str(steps),
                   REPEATS=str(repeats))
        out = subprocess.run(["taskset", "-c", cpu, "yade", "-j1", "-n", "-x", script], capture_output=True,
                             text=True, env=env)
        bench = [l for l in out.stdout.splitlines() if l.startswith("BENCH ")]
        if out.returncode != 0 or not bench:
            sys.exit("YADE failed on N = %d (exit %d):\n%s" % (k, out.returncode, out.stderr[-2000:]))
        b = json.loads(bench[0][6:])
        res[k] = (b["ns_per_particle_step"], b["contacts_per_particle"])
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--native", required=True)
    ap.add_argument("--portable", required=True)
    ap.add_argument("--n", default="2000,10000")
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--types", type=int, default=24)
    ap.add_argument("--results", default=os.path.join(HERE, "results"))
    # The core every code runs on, one after the other. On this 2-vCPU machine core 1 is at
    # times 10-40 % slower than core 0 (another tenant, it seems), so core 0 since session 7.
    ap.add_argument("--cpu", default="0")
    # YADE in the same run where it is installed (run.sh installs it unless given --yade no), else the
    # figures of vs_yade's own earlier run, labelled so.
    ap.add_argument("--yade", choices=["auto", "yes", "no"], default="auto")
    a = ap.parse_args()
    run_yade = a.yade == "yes" or (a.yade == "auto" and shutil.which("yade") is not None)
    if a.yade == "yes" and shutil.which("yade") is None:
        sys.exit("--yade yes: no yade on PATH (Debian package yade)")
    n = [int(v) for v in a.n.split(",")]
    res = a.results
    packings = os.path.join(res, "packings")
    os.makedirs(packings, exist_ok=True)
    load = open("/proc/loadavg").read().split()[:3]
    print("load average before:", " ".join(load), file=sys.stderr)
    native = bench_grainfit(a.native, n, a.steps, a.repeats, a.cpu, packings)
    portable = bench_grainfit(a.portable, n, a.steps, a.repeats, a.cpu)
    lammps = {}
    for k in n:
        out = subprocess.run([sys.executable, os.path.join(HERE, "lammps_bench.py"), "--packing",
                              os.path.join(packings, "packing_%d.txt" % k), "--first",
                              os.path.join(packings, "first_step_%d.txt" % k), "--steps", str(a.steps), "--repeats",
                              str(a.repeats), "--types", str(a.types), "--cpu", a.cpu, "--workdir", os.path.join(res, "lammps_%d" % k)],
                             capture_output=True, text=True, check=True).stdout
        lammps[k] = json.loads([l for l in out.splitlines() if l.startswith("BENCH ")][0][6:])
    yade = {}
    yade_label = "YADE"
    ypath = os.path.join(HERE, "..", "vs_yade", "results", "bench.csv")
    if run_yade:
        yade = bench_yade(n, a.steps, a.repeats, a.cpu, packings)
    elif os.path.exists(ypath):
        yade_label = "YADE (vs_yade, earlier run)"
        for row in csv.DictReader(open(ypath)):
            if row["code"] == "yade" and row["threads"] == "1":
                yade[int(row["N"])] = (float(row["ns_per_particle_step"]), float(row["contacts_per_particle"]))
    load_after = open("/proc/loadavg").read().split()[:3]

    rows = []
    for k in n:
        g, p, l = native[k], portable[k], lammps[k]
        rows.append(("grainfit native", k, g[0], g[1], g[2], g[0] / g[2], g[1] / g[2]))
        rows.append(("grainfit portable", k, p[0], p[1], p[2], p[0] / p[2], p[1] / p[2]))
        rows.append(("LAMMPS", k, l["ns_per_particle_step"], l["cpu_ns_per_particle_step"],
                     l["contacts_per_particle_mean"], l["ns_per_contact_step"], l["cpu_ns_per_contact_step"]))
        if k in yade:
            y = yade[k]
            rows.append((yade_label, k, y[0], float("nan"), y[1], y[0] / y[1], float("nan")))
    with open(os.path.join(res, "bench.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["code", "N", "wall_ns_per_particle_step", "cpu_ns_per_particle_step", "contacts_per_particle",
                    "wall_ns_per_contact_step", "cpu_ns_per_contact_step"])
        for r in rows:
            w.writerow([r[0], r[1]] + ["%.1f" % v if v == v else "" for v in r[2:4]] + ["%.3f" % r[4]] +
                       ["%.1f" % v if v == v else "" for v in r[5:]])
    with open(os.path.join(res, "lammps.json"), "w") as f:
        json.dump(lammps, f, indent=1)
    lines = ["# grainfit, LAMMPS and YADE on the same packings", "",
             "One run of `experiments/vs_lammps/run.sh --n %s --steps %d --repeats %d` (one thread, core %s; "
             "load average %s before, %s after). Medians of %d runs; cpu = process CPU time (leaves out "
             "time spent waiting for the core on this shared machine)." % (a.n, a.steps, a.repeats, a.cpu, " ".join(load),
                                                                        " ".join(load_after), a.repeats), "",
             "| code | N | ns / particle-step (wall) | (cpu) | contacts / particle | ns / contact-step (wall) | (cpu) |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        fmt = lambda v: "%.1f" % v if v == v else "—"
        lines.append("| %s | %d | %s | %s | %.2f | %s | %s |" % (r[0], r[1], fmt(r[2]), fmt(r[3]), r[4], fmt(r[5]),
                                                              fmt(r[6])))
    lines += ["", "LAMMPS times the undamped law after %d damped settling steps at fixed cell (without its "
              "tangential history the released packing would unjam): mean p over the timed steps %s kPa, "
              "contacts per particle %s." % (lammps[n[0]]["settle_steps"],
                                             " / ".join("%.0f (N = %d)" % (lammps[k]["p_timed_kPa"], k) for k in n),
                                             " / ".join("%.2f" % lammps[k]["contacts_per_particle_mean"] for k in n)),
              "grainfit continues from the prepared state under its stress servo (p = 200 kPa). " +
              ("YADE (experiments/vs_yade/yade_bench.py, `yade -j1`, the same core) holds the same packing at "
               "p = 200 kPa with PeriTriaxController; wall time only (its cpu time is not measured)." if run_yade else
               "YADE: experiments/vs_yade/results/bench.csv, its own earlier run on the same packings, wall time.")]
    lines += ["", "First-step stress on the same positions (at rest, no history: normal forces only), Pa:", "",
              "| N | contacts (grainfit / LAMMPS) | p grainfit | p LAMMPS | p difference | largest component difference / p | Kn binning bound |",
              "|---|---|---|---|---|---|---|"]
    for k in n:
        l = lammps[k]
        pg = sum(l["grainfit_first_stress_Pa"][:3]) / 3
        pl = sum(l["lammps_first_stress_Pa"][:3]) / 3
        lines.append("| %d | %d / %d | %.1f | %.1f | %.3f %% | %.3f %% | %.1f %% |" % (
            k, l["grainfit_first_contacts"], round(l["contacts_per_particle_first"] * k), pg, pl, 100 * l["p_rel_diff"],
            100 * l["max_component_rel_diff_of_p"], 100 * l["kn_binning_max_rel"]))
    with open(os.path.join(res, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
