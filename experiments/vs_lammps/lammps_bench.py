#!/usr/bin/env python3
"""Time LAMMPS's step on a packing that grainfit's bench_step exported, with the closest law it has.

    lammps_bench.py --packing packing_10000.txt --first first_step_10000.txt --steps 500 --repeats 3 \
                    --workdir DIR [--types 24] [--lmp lmp] [--cpu 1]

The same spheres in the same periodic cell, Table 2 model (Ec = 2e5 kPa, αs = 0.2, φc = 25°,
αr = 7.5, ηr = 0.22), no damping, no servo (the cell is fixed). `pair granular` with
  hooke kn 0                 Kn = 2·Ec·R1R2/(R1+R2)                        (eq. 5)
  tangential linear_history  kt = αs·Kn, no damping, μ = tan φc           (eqs. 2, 5)
  rolling sds                LAMMPS's rolling spring acts on the rolling displacement
                             ξ = Reff·θ (Reff = R1R2/(R1+R2)) and its torque is Reff·F_roll,
                             so Kr = k_roll·Reff²: k_roll = αr·R1R2·Ks/Reff² (eq. 5); its limit
                             |M| ≤ Reff·μ_roll·Fn is eq. 3's ηr·min(R)·Fn with
                             μ_roll = ηr·min(R)/Reff.
Hooke stiffnesses are per type pair in LAMMPS, so the radii are binned into `--types` equal-width
bins and each pair of types gets the constants of its two bins' mean radii; contact detection
and overlaps use each sphere's own radius. The first-step stress (at rest, no history: normal
forces only) is compared with grainfit's on the same positions; the binning bounds the
difference (printed as `kn_binning_max_rel`, the largest relative Kn error over the contacts'
radius pairs, an upper bound of the stress difference).

Released from rest without its tangential history, the packing would unjam in an undamped run,
so it first settles for `--settle` steps with contact damping (about 0.2 of critical) at fixed
cell; the timed runs then use the undamped law. ns per contact-step divides by the mean number of
contacts over the timed steps (thermo every steps/10); their mean p is printed too.

Prints one JSON line starting with BENCH.
"""
import argparse
import json
import math
import os
import re
import subprocess

EC, ALPHA_S, PHI_C, ALPHA_R, ETA_R, RHO = 2e8, 0.2, math.radians(25), 7.5, 0.22, 2650.0


def read_packing(path):
    lines = [l for l in open(path) if not l.startswith("#")]
    L = list(map(float, lines[0].split()))
    spheres = [tuple(map(float, l.split())) for l in lines[1:]]
    return L, spheres


def constants(r1, r2):
    kn = 2 * EC * r1 * r2 / (r1 + r2)
    ks = ALPHA_S * kn
    reff = r1 * r2 / (r1 + r2)
    kr = ALPHA_R * r1 * r2 * ks
    return kn, ks, kr / reff**2, ETA_R * min(r1, r2) / reff


def write_inputs(workdir, L, spheres, ntypes, dt, steps, repeats, settle):
    radii = [s[3] for s in spheres]
    lo, hi = min(radii), max(radii)
    width = (hi - lo) / ntypes

    def type_of(r):
        return min(ntypes - 1, int((r - lo) / width)) if width > 0 else 0

    sums = [0.0] * ntypes
    counts = [0] * ntypes
    for r in radii:
        sums[type_of(r)] += r
        counts[type_of(r)] += 1
    rep = [sums[t] / counts[t] if counts[t] else lo + (t + 0.5) * width for t in range(ntypes)]
    # Worst relative Kn error of the binning over all radius pairs of the sample's bins.
    worst = 0.0
    for t in range(ntypes):
        for u in range(t, ntypes):
            for r1 in (lo + t * width, lo + (t + 1) * width):
                for r2 in (lo + u * width, lo + (u + 1) * width):
                    exact = constants(r1, r2)[0]
                    worst = max(worst, abs(constants(rep[t], rep[u])[0] / exact - 1))
    with open(os.path.join(workdir, "packing.data"), "w") as f:
        f.write("grainfit bench packing\n\n%d atoms\n%d atom types\n\n" % (len(spheres), ntypes))
        f.write("0 %.17g xlo xhi\n0 %.17g ylo yhi\n0 %.17g zlo zhi\n\nAtoms # sphere\n\n" % tuple(L))
        for k, (x, y, z, r) in enumerate(spheres):
            f.write("%d %d %.17g %.17g %.17g %.17g %.17g\n" % (k + 1, type_of(r) + 1, 2 * r, RHO, x, y, z))
    skin = 0.1 * 2 * sum(radii) / len(radii)  # grainfit's default, 0.1 mean diameter
    mean_mass = RHO * 4 / 3 * math.pi * (sum(r**3 for r in radii) / len(radii))

    def coeffs(damped):
        out = []
        for t in range(ntypes):
            for u in range(t, ntypes):
                kn, kt, kroll, muroll = constants(rep[t], rep[u])
                # Settling only: about 0.2 of critical normal damping (mass_velocity: F = −η·meff·vn),
                # the same ratio tangentially, and some rolling damping; the timed law has none.
                eta = 0.4 * math.sqrt(kn / (mean_mass / 2)) if damped else 0.0
                groll = 0.2 * math.sqrt(kroll * mean_mass / 2) if damped else 0.0
                out.append("pair_coeff %d %d hooke %.10g %.10g damping mass_velocity tangential linear_history %.10g %.10g "
                           "%.10g rolling sds %.10g %.10g %.10g" % (t + 1, u + 1, kn, eta, kt, 1.0 if damped else 0.0,
                                                                    math.tan(PHI_C), kroll, groll, muroll))
        return "\n".join(out)

    runs = "\n".join("run %d" % steps for _ in range(repeats))
    inp = f"""units si
atom_style sphere
boundary p p p
comm_modify vel yes
read_data packing.data
pair_style granular
{coeffs(False)}
neighbor {skin:.10g} bin
neigh_modify delay 0 every 1 check yes
fix integrate all nve/sphere
timestep {dt:.17g}
compute p all pressure NULL virial
compute cn all contact/atom
compute nc all reduce sum c_cn
thermo_style custom step c_p[1] c_p[2] c_p[3] c_p[4] c_p[5] c_p[6] c_nc
thermo_modify format float %.17g
thermo {max(1, steps // 10)}
run 0
# Released from rest without its tangential history the packing would unjam; settle it with
# contact damping at fixed cell first, then time the undamped law.
{coeffs(True)}
run {settle}
{coeffs(False)}
{runs}
"""
    with open(os.path.join(workdir, "in.bench"), "w") as f:
        f.write(inp)
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--packing", required=True)
    ap.add_argument("--first", required=True, help="grainfit's first_step_<N>.txt (dt and stress)")
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--types", type=int, default=24)
    ap.add_argument("--settle", type=int, default=3000, help="damped steps before the timed ones")
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--lmp", default="lmp")
    ap.add_argument("--cpu", default="1", help="core to pin LAMMPS to (taskset -c)")
    a = ap.parse_args()
    os.makedirs(a.workdir, exist_ok=True)
    L, spheres = read_packing(a.packing)
    first = [l for l in open(a.first) if not l.startswith("#")][0].split()
    dt, g_contacts = float(first[0]), int(first[1])
    g_stress = list(map(float, first[2:8]))  # xx yy zz yz xz xy
    worst = write_inputs(a.workdir, L, spheres, a.types, dt, a.steps, a.repeats, a.settle)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    out = subprocess.run(["taskset", "-c", a.cpu, a.lmp, "-in", "in.bench", "-log", "log.lammps", "-screen", "none"],
                         cwd=a.workdir, env=env, capture_output=True, text=True)
    log = open(os.path.join(a.workdir, "log.lammps")).read()
    if out.returncode != 0:
        raise SystemExit("lmp failed (%d): %s\n%s" % (out.returncode, out.stderr[-2000:], log[-2000:]))
    # One segment per run (run 0, the settling run, the timed runs), each ending with its Loop
    # time line. Thermo rows: step, p1..p6 (xx yy zz xy xz yz in LAMMPS's order), 2·contacts.
    segments = []
    for seg in log.split("Loop time of ")[:-1]:
        rows = []
        for line in seg.splitlines():
            f = line.split()
            if len(f) == 8 and re.fullmatch(r"\d+", f[0]):
                try:
                    rows.append([float(v) for v in f])
                except ValueError:
                    pass
        segments.append(rows)
    s0 = segments[0][0]
    l_stress = [s0[1], s0[2], s0[3], s0[6], s0[5], s0[4]]  # to xx yy zz yz xz xy
    loops = [(float(m.group(1)), int(m.group(2))) for m in re.finditer(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", log)]
    cpu_use = [float(m.group(1)) for m in re.finditer(r"([0-9.]+)% CPU use with", log)]
    timed = [(t, st, c) for (t, st), c in list(zip(loops, cpu_use))[2:]]
    n = len(spheres)
    ns = sorted(1e9 * t / (st * n) for t, st, c in timed)
    cpu_ns = sorted(1e9 * t * c / 100 / (st * n) for t, st, c in timed)
    # Contacts and p during the timed runs: the mean over their thermo rows (each run's first row
    # repeats the previous run's last).
    trows = [r for seg in segments[2:] for r in seg[1:]]
    contacts_mean = sum(r[7] for r in trows) / 2 / len(trows)
    p_timed_kPa = sum((r[1] + r[2] + r[3]) / 3 for r in trows) / len(trows) / 1e3
    settle_rows = segments[1]
    p_g = sum(g_stress[:3]) / 3
    p_l = sum(l_stress[:3]) / 3
    print("BENCH " + json.dumps({
        "code": "lammps", "N": n, "threads": 1, "types": a.types,
        "ns_per_particle_step": ns[len(ns) // 2], "cpu_ns_per_particle_step": cpu_ns[len(cpu_ns) // 2], "all_ns": ns,
        "contacts_per_particle_first": s0[7] / 2 / n, "contacts_per_particle_mean": contacts_mean / n,
        "contacts_per_particle_after_settling": settle_rows[-1][7] / 2 / n, "p_timed_kPa": p_timed_kPa,
        "settle_steps": a.settle,
        "ns_per_contact_step": ns[len(ns) // 2] * n / contacts_mean,
        "cpu_ns_per_contact_step": cpu_ns[len(cpu_ns) // 2] * n / contacts_mean,
        "grainfit_first_contacts": g_contacts, "grainfit_first_stress_Pa": g_stress, "lammps_first_stress_Pa": l_stress,
        "p_rel_diff": p_l / p_g - 1,
        "max_component_rel_diff_of_p": max(abs(x - y) for x, y in zip(l_stress, g_stress)) / p_g,
        "kn_binning_max_rel": worst, "dt_s": dt}), flush=True)


if __name__ == "__main__":
    main()
