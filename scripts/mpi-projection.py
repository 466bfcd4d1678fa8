#!/usr/bin/env python3
"""Projected wall time of a calibration over W MPI workers, from one measured run.

    scripts/mpi-projection.py <output>/report.json <its calibrate log> W [W ...] [--seeds-per-point M]

The stages hand the evaluator batches of independent runs and wait for each batch. The log's
progress lines ("  k/n [stage] ...") give the batches (n runs each, k restarting at 1), and the
report's evaluations give each run's measured wall time. A batch over W workers takes the
makespan of its runs dealt longest first to the next free worker (what the pool does, with the
costs known); the rest of the measured wall time (rank 0's own work: fits, reports) is kept as
measured. Each worker is assumed to have its own core and to run each evaluation as fast as it
ran in the measured run, so this is a projection, not a measurement. --seeds-per-point M
(measured with M = 1) projects fidelity.seeds_per_point = M: every run of a batch M times.
"""
import heapq
import json
import re
import sys

LINE = re.compile(r"^  (\d+)/(\d+) \[([^\]]*)\] (\S+) \(([^)]*)\) (preparation only: )?(?:eta_r (\S+) )?knob (\S+) phi_c (\S+) seed (\d+):")


def batches_of(log_path, evaluations):
    """The measured wall times, grouped into the batches the stages asked for."""
    unused = {}
    for e in evaluations:
        key = (e["stage"], e["test"], e["group"], bool(e["prepare_only"]), e["seed"],
               f"{e['params']['density_knob']:+.3f}", f"{e['params']['phi_c_deg']:.2f}",
               None if e["prepare_only"] else f"{e['params']['eta_r']:.4f}")
        unused.setdefault(key, []).append(e["wall_s"])
    batches, current = [], []
    for line in open(log_path, errors="replace"):
        m = LINE.match(line)
        if not m:
            continue
        k, n = int(m.group(1)), int(m.group(2))
        prepare_only = m.group(6) is not None
        key = (m.group(3), m.group(4), m.group(5), prepare_only, int(m.group(10)), m.group(8), m.group(9),
               None if prepare_only else m.group(7))
        wall = unused[key].pop(0) if unused.get(key) else float(line.rsplit("(", 1)[1].split()[0])
        if k == 1 and current:
            batches.append(current)
            current = []
        current.append(wall)
        if k == n:
            batches.append(current)
            current = []
    if current:
        batches.append(current)
    return batches


def makespan(runs, workers):
    free = [0.0] * workers
    for r in sorted(runs, reverse=True):
        t = heapq.heappop(free) if len(free) >= workers else 0.0
        heapq.heappush(free, t + r)
    return max(free)


def main():
    args = sys.argv[1:]
    m = 1
    if "--seeds-per-point" in args:
        i = args.index("--seeds-per-point")
        m = int(args[i + 1])
        del args[i:i + 2]
    if len(args) < 3:
        sys.exit(__doc__)
    report = json.load(open(args[0]))
    batches = batches_of(args[1], report["evaluations"])
    measured_wall = report["wall_time_s"]
    measured_parallel = report.get("config", {}).get("optimiser", {}).get("parallel", 2)
    ran = sum(makespan(b, measured_parallel) for b in batches)
    overhead = max(0.0, measured_wall - ran)
    sizes = sorted(len(b) for b in batches)
    total = sum(sum(b) for b in batches)
    batches = [b * m for b in batches]
    print(f"seeds_per_point {m}: {len(batches)} batches, {sum(sizes) * m} runs, {total * m:.0f} s of evaluations; batch sizes: "
          f"median {sizes[len(sizes) // 2] * m}, largest {sizes[-1] * m}; rank 0's own work {overhead:.0f} s")
    print("| workers | projected wall | speed-up over 1 worker |")
    print("|---|---|---|")
    one = sum(makespan(b, 1) for b in batches) + overhead
    for w in (int(x) for x in args[2:]):
        t = sum(makespan(b, w) for b in batches) + overhead
        print(f"| {w} | {t:.0f} s ({t / 60:.1f} min) | {one / t:.2f}x |")


if __name__ == "__main__":
    main()
