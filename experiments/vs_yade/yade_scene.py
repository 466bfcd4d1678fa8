# A periodic drained triaxial test in YADE with the same protocol as grainfit's `dem`
# (core/src/preparation.cpp, core/src/paths.cpp), so that the two codes can be compared
# scene for scene. Run inside YADE (Debian package yade, 2023.02a):
#
#   CFG=case.json OUT=dir yade -j1 -n -x experiments/vs_yade/yade_scene.py
#
# case.json (SI units): N, rmin, rmax, density, Pc, Ec, alpha_s, phi_c, phi_c_comp, alpha_r,
# eta_r, sigma_A, seed, cloud_solid_fraction, fast_inertia, slow_inertia, damping_comp,
# stress_tol, uf_tol, release_min_steps, inertia (shear), eps_max, dt_safety, record_every.
#
# Protocol, step by step as in grainfit:
#  1. a cloud of N spheres, radii uniform in [rmin, rmax], at the given solid fraction;
#  2. isotropic compaction to Pc with PeriTriaxController (dynCell), Cundall damping 0.2, the
#     largest strain rate from the inertia number fast_inertia until p > Pc/2 and slow_inertia
#     after, adhesion σA on every contact that forms and friction φc,comp;
#  3. adhesion removed from every contact and friction restored to φc, at least
#     release_min_steps steps, then equilibrium again (stress within stress_tol, Uf < uf_tol);
#  4. drained shear without damping: lateral stresses held at Pc, axial log strain at the rate
#     of the inertia number I = ε̇·d̄·sqrt(ρ/Pc), to eps_max.
# Contact law: CohFrictMat + Law2_ScGeom6D_CohFrictPhys_CohesionMoment with useIncrementalForm
# and always_use_moment_law (without them the rolling moment is not applied). Checked on a
# two-sphere contact: kn = 2·Ec·R1R2/(R1+R2), ks = αs·kn, kr = αr·ks·R1R2, rolling limit
# ηr·min(R1,R2)·Fn, adhesion σA·min(R1,R2)² — the paper's eqs. 1-8, as in grainfit.
# Output: OUT/curve.csv (soil mechanics signs: compression and contraction positive) and
# OUT/log.json (porosities, steps and wall time of every stage, ns per particle-step).
import json
import math
import os
import time

from yade import pack, utils

cfg = json.load(open(os.environ["CFG"]))
out = os.environ.get("OUT", ".")
os.makedirs(out, exist_ok=True)

N, rmin, rmax = cfg["N"], cfg["rmin"], cfg["rmax"]
rho, Pc = cfg["density"], cfg["Pc"]
phi_c = math.radians(cfg["phi_c"])
phi_comp = math.radians(cfg.get("phi_c_comp", cfg["phi_c"]))
sigma_A = cfg.get("sigma_A", 0.0)
rmean = 0.5 * (rmin + rmax)
d_mean = 2 * rmean


def strain_rate(inertia):
    """ε̇ (1/s) of the inertia number I = ε̇·d̄·sqrt(ρ/Pc)."""
    return inertia / (d_mean * math.sqrt(rho / Pc))


# 1. Cloud in a cubic periodic cell — or, with "packing_txt", a packing prepared elsewhere
# (cell lengths, then x y z r per line): then steps 1-3 are skipped and the shear starts at once,
# which separates the preparation from the shear when the two codes disagree.
O.periodic = True
packing = cfg.get("packing_txt")
if packing:
    rows_txt = [l.split() for l in open(packing) if not l.startswith("#")]
    Lx, Ly, Lz = map(float, rows_txt[0])
    O.cell.hSize = Matrix3(Lx, 0, 0, 0, Ly, 0, 0, 0, Lz)
    L = Lx
    phi_comp, sigma_A = phi_c, 0.0
else:
    solid = N * 4.0 / 3.0 * math.pi * (rmin + rmax) * (rmin ** 2 + rmax ** 2) / 4.0  # E[r³] for uniform r
    L = (solid / cfg.get("cloud_solid_fraction", 0.25)) ** (1.0 / 3.0)
    O.cell.hSize = Matrix3(L, 0, 0, 0, L, 0, 0, 0, L)
mat = O.materials.append(CohFrictMat(
    young=cfg["Ec"], poisson=cfg["alpha_s"], density=rho, frictionAngle=phi_comp,
    momentRotationLaw=True, alphaKr=cfg["alpha_r"], etaRoll=cfg["eta_r"], alphaKtw=0.0, etaTwist=-1,
    isCohesive=sigma_A > 0, normalCohesion=sigma_A, shearCohesion=sigma_A, fragile=True))
if packing:
    O.bodies.append([utils.sphere(tuple(map(float, r[:3])), float(r[3]), material=mat) for r in rows_txt[1:]])
else:
    sp = pack.SpherePack()
    sp.makeCloud((0, 0, 0), (L, L, L), rMean=rmean, rRelFuzz=(rmax - rmin) / (rmax + rmin), num=N,
                 periodic=True, seed=cfg.get("seed", 1))
    O.bodies.append([utils.sphere(c, r, material=mat) for c, r in sp])

ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=False, setCohesionOnNewContacts=sigma_A > 0)
law = Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True, always_use_moment_law=True)
fast, slow = strain_rate(cfg["fast_inertia"]), strain_rate(cfg["slow_inertia"])
triax = PeriTriaxController(dynCell=True, goal=(-Pc, -Pc, -Pc), stressMask=7, maxStrainRate=(fast,) * 3,
                            maxUnbalanced=cfg["uf_tol"], relStressTol=cfg["stress_tol"], doneHook="compacted()")
newton = NewtonIntegrator(damping=cfg["damping_comp"])
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [ip2], [law]),
    GlobalStiffnessTimeStepper(timestepSafetyCoefficient=cfg["dt_safety"], timeStepUpdateInterval=50),
    triax,
    newton,
    PyRunner(iterPeriod=100, command="watch()"),
]

stage = {"name": "compaction", "t0": time.time(), "it0": 0}
log = {"N": len(O.bodies), "L0": L, "stages": [], "code": "yade"}
rows = []


def mean_pressure():
    s = utils.getStress()
    return -(s[0, 0] + s[1, 1] + s[2, 2]) / 3.0


def watch():
    if stage["name"] == "compaction" and triax.maxStrainRate[0] == fast and mean_pressure() > 0.5 * Pc:
        triax.maxStrainRate = (slow,) * 3
    if O.iter % 20000 == 0:
        print("it=%d %s n=%.4f Uf=%.2e p=%.1f kPa" % (O.iter, stage["name"], utils.porosity(),
              utils.unbalancedForce(), mean_pressure() / 1e3), flush=True)


def end_stage(next_name):
    log["stages"].append({"name": stage["name"], "wall_s": time.time() - stage["t0"],
                          "steps": O.iter - stage["it0"], "dt_s": O.dt, "porosity": utils.porosity(),
                          "unbalanced_force": utils.unbalancedForce(),
                          "coordination": utils.avgNumInteractions()})
    stage.update(name=next_name, t0=time.time(), it0=O.iter)


def compacted():
    end_stage("release")
    log["n_after_compaction"] = utils.porosity()
    for i in O.interactions:  # 3. adhesion off everywhere, friction back to φc
        i.phys.normalAdhesion = 0
        i.phys.shearAdhesion = 0
        i.phys.cohesionBroken = True
        i.phys.tangensOfFrictionAngle = math.tan(phi_c)
    ip2.setCohesionOnNewContacts = False
    O.materials[mat].isCohesive = False
    O.materials[mat].frictionAngle = phi_c
    triax.maxStrainRate = (slow,) * 3
    triax.doneHook = "released()"


def released():
    if O.iter - stage["it0"] < cfg["release_min_steps"]:
        return
    start_shear()


def start_shear():
    end_stage("shear")
    log["n0"] = utils.porosity()
    log["coordination0"] = utils.avgNumInteractions()
    newton.damping = 0.0
    rate = strain_rate(cfg["inertia"])
    log["strain_rate"] = rate
    O.cell.trsf = Matrix3.Identity
    triax.stressMask = 3  # x, y stress-controlled at Pc; z strain-controlled
    # The goal lies beyond eps_max: PeriTriaxController slows down as it nears its goal, and the
    # test must end at the full rate (shear_watch stops it at eps_max).
    triax.goal = (-Pc, -Pc, -(cfg["eps_max"] + 0.02))
    triax.maxStrainRate = (10 * rate, 10 * rate, rate)
    triax.maxUnbalanced = 1e9  # done when the strain goal is reached, whatever Uf
    triax.doneHook = ""
    record()


def record():
    s = utils.getStress()
    t = O.cell.trsf
    ea = -math.log(t[2, 2])
    ev = -math.log(t[0, 0] * t[1, 1] * t[2, 2])
    s1, s3 = -s[2, 2], -0.5 * (s[0, 0] + s[1, 1])
    rows.append((ea, ev, s1 - s3, (s1 + 2 * s3) / 3.0, s1, s3, utils.porosity(), utils.avgNumInteractions(),
                 utils.unbalancedForce(), O.iter - stage["it0"], time.time() - stage["t0"]))
    last = rows[-1]
    if len(rows) == 1 or ea >= last_print[0] + 0.05:
        last_print[0] = ea
        print("shear eps_a=%.3f q=%.1f kPa eps_v=%.4f  %.0f s" % (ea, last[2] / 1e3, ev, last[-1]), flush=True)


last_print = [0.0]
record_every = cfg.get("record_every", 1e-3)
next_record = [record_every]


def shear_watch():
    if stage["name"] != "shear":
        return
    ea = -math.log(O.cell.trsf[2, 2])
    if ea >= cfg["eps_max"]:
        sheared()
    elif ea >= next_record[0]:
        next_record[0] += record_every
        record()


O.engines = O.engines + [PyRunner(iterPeriod=10, command="shear_watch()")]


def sheared():
    record()
    end_stage("done")
    shear = log["stages"][-1]
    log["shear_ns_per_particle_step"] = 1e9 * shear["wall_s"] / (shear["steps"] * len(O.bodies))
    log["total_wall_s"] = sum(s["wall_s"] for s in log["stages"])
    with open(os.path.join(out, "curve.csv"), "w") as f:
        f.write("eps_a_pct,eps_v_pct,q_kPa,p_kPa,sigma1_kPa,sigma3_kPa,porosity,coordination,unbalanced_force,step,wall_s\n")
        for r in rows:
            f.write("%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.5g,%.4g,%d,%.3f\n" % (
                100 * r[0], 100 * r[1], r[2] / 1e3, r[3] / 1e3, r[4] / 1e3, r[5] / 1e3, r[6], r[7], r[8], r[9], r[10]))
    with open(os.path.join(out, "log.json"), "w") as f:
        json.dump(log, f, indent=1)
    O.pause()


if packing:
    # No preparation: the imported packing is at equilibrium at Pc; one step creates the contacts.
    triax.doneHook = ""
    O.run(1, True)
    log["n_after_compaction"] = utils.porosity()
    start_shear()
t_start = time.time()
O.run()
O.wait()
