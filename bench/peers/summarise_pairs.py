#!/usr/bin/env python3
"""Summary of the `row` lines of bench_icp_pairs and bench_icp_peers --pairs
(columns: row, impl, scene, pair, method, threads, run, iterations, t_err_m,
r_err_deg, wall_ms, cpu_ms; bench/peers/pair_files.hpp).

Per pair: the median wall and CPU time over the runs (the pose is the same in
every run). Per scene, method and thread count: medians over the pairs of those,
of the errors and of the iterations, and the Open3D / rescuemap ratios of the
median times (> 1: rescuemap faster)."""
import statistics
import sys
from collections import defaultdict


def main(path):
    runs = defaultdict(list)  # (impl, scene, method, threads, pair) -> [(it, te, re, wall, cpu)]
    with open(path) as f:
        for line in f:
            c = line.rstrip("\n").split("\t")
            if not c or c[0] != "row":
                continue
            key = (c[1], c[2], c[4], int(c[5]), int(c[3]))
            runs[key].append((int(c[7]), float(c[8]), float(c[9]), float(c[10]), float(c[11])))
    med = statistics.median
    per_pair = {}
    for key, v in runs.items():
        per_pair[key] = (med(x[0] for x in v), med(x[1] for x in v), med(x[2] for x in v),
                         med(x[3] for x in v), med(x[4] for x in v), len(v))
    print("per pair (median of the runs):")
    print("| impl | scene | method | threads | pair | iterations | t_err cm | r_err deg | wall ms | cpu ms | runs |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for key in sorted(per_pair):
        it, te, re, wall, cpu, n = per_pair[key]
        print(f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {key[4]} | {it:g} | {100 * te:.2f} | {re:.3f} | "
              f"{wall:.0f} | {cpu:.0f} | {n} |")
    groups = defaultdict(list)
    for key, v in per_pair.items():
        groups[key[:4]].append(v)
    summary = {}
    for g, vs in groups.items():
        summary[g] = tuple(med(v[i] for v in vs) for i in range(5)) + (max(v[1] for v in vs), len(vs))
    print()
    print("medians over the pairs; ratio = Open3D / rescuemap of the median times:")
    print("| scene | method | threads | impl | pairs | iterations | t_err cm (max) | r_err deg | wall ms | cpu ms |"
          " wall ratio | cpu ratio |")
    print("|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for g in sorted(summary, key=lambda k: (k[1], k[2], k[3], k[0] != "rescuemap")):
        impl, scene, method, threads = g
        it, te, re, wall, cpu, te_max, n = summary[g]
        ratio = ""
        if impl == "open3d" and ("rescuemap", scene, method, threads) in summary:
            o = summary[("rescuemap", scene, method, threads)]
            ratio = f" {wall / o[3]:.2f}x | {cpu / o[4]:.2f}x |"
        else:
            ratio = " | |"
        print(f"| {scene} | {method} | {threads} | {impl} | {n} | {it:g} | {100 * te:.2f} ({100 * te_max:.2f}) | "
              f"{re:.3f} | {wall:.0f} | {cpu:.0f} |{ratio}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "rows.tsv")
