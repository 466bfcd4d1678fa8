# Time YADE's step on a packing that grainfit's bench_step exported (same spheres, same cell,
# same Table 2 model with rolling resistance: αr = 7.5, ηr = 0.22, no twisting), held at
# p = 200 kPa by PeriTriaxController — the same work grainfit's bench_step times.
#
#   PACKING=packing_10000.txt STEPS=300 REPEATS=3 yade -j1 -n -x experiments/vs_yade/yade_bench.py
#
# Prints one JSON line: N, threads, ns per particle-step (median and all repeats), contacts/N.
import json
import math
import os
import time

from yade import utils

lines = [l for l in open(os.environ["PACKING"]) if not l.startswith("#")]
Lx, Ly, Lz = map(float, lines[0].split())
O.periodic = True
O.cell.hSize = Matrix3(Lx, 0, 0, 0, Ly, 0, 0, 0, Lz)
mat = O.materials.append(CohFrictMat(young=2e8, poisson=0.2, density=2650, frictionAngle=math.radians(25),
                                     momentRotationLaw=True, alphaKr=7.5, etaRoll=0.22, alphaKtw=0.0, etaTwist=-1,
                                     isCohesive=False))
O.bodies.append([utils.sphere(tuple(map(float, l.split()[:3])), float(l.split()[3]), material=mat) for l in lines[1:]])
Pc = 2e5
rate = 1e-3 / (0.04 * math.sqrt(2650 / Pc))
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D()], [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys()],
                    [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True, always_use_moment_law=True)]),
    GlobalStiffnessTimeStepper(timestepSafetyCoefficient=0.8, timeStepUpdateInterval=50),
    PeriTriaxController(dynCell=True, goal=(-Pc, -Pc, -Pc), stressMask=7, maxStrainRate=(rate,) * 3,
                        maxUnbalanced=1e-9, relStressTol=1e-9),
    NewtonIntegrator(damping=0.0),
]
steps = int(os.environ.get("STEPS", "500"))
O.run(200, True)  # first collider pass, interactions created, time step settled
ns = []
for _ in range(int(os.environ.get("REPEATS", "3"))):
    t0 = time.perf_counter()
    O.run(steps, True)
    ns.append(1e9 * (time.perf_counter() - t0) / (steps * len(O.bodies)))
print("BENCH " + json.dumps({"N": len(O.bodies), "threads": O.numThreads, "ns_per_particle_step": sorted(ns)[len(ns) // 2],
                             "all_ns": ns, "contacts_per_particle": O.interactions.countReal() / len(O.bodies),
                             "p_kPa": -utils.getStress().trace() / 3e3, "dt_s": O.dt}), flush=True)
