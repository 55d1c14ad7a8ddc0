#!/usr/bin/env python3
"""The verdict of scripts/test_server_load.sh step 8(b): the mapper's pace during each
attack vs unloaded (issue 15: within 10 %), from the runs the step recorded.

   attack_pace.py RUNS BOUND PATHOLOGY

RUNS has one line per pace run, in the order they ran:
   MODE ROUND FIRST HTTP_CPU OTHER_CPU STATUS_JSON ATTACK_LINE
(MODE none = unloaded; FIRST = first scan started after the attack was established;
STATUS_JSON = the run's final /api/status, looked up next to RUNS by its file name).
Rounds: U S C H U S C H ... U, so attacked run r lies between unloaded runs r and r+1.

Per run the mapper's wall time inside add_scan over scans FIRST..n-1 (time_ms of the
scan reports); its ratio to the mean of the two unloaded runs around it over the same
scans; per attack the median of the ratios. The median must stay <= BOUND when the
unloaded runs agree with each other within BOUND (max / min of their mapper times):
only then can the runs resolve BOUND. When they do not (a machine busy with other
work: other sessions' processes are not ranked below the mapper by nice), the verdict
says so and the median must stay <= PATHOLOGY (a mapper that waits on clients).
Exit 0 when every attack meets its bound, 1 otherwise."""
import json, os, statistics, sys


def main(path, bound, pathology):
    runs = []
    for line in open(path):
        mode, rnd, first, http_cpu, other_cpu, status, said = line.split()
        status = os.path.join(os.path.dirname(os.path.abspath(path)), os.path.basename(status))
        reports = sorted(json.load(open(status))["scan_reports"], key=lambda r: r["index"])
        runs.append(dict(mode=mode, rnd=int(rnd), first=int(first), http=float(http_cpu), cpu=float(other_cpu),
                         t=[r["time_ms"] / 1000 for r in reports], said=said.replace(",", " ")))
    n = len(runs[0]["t"])
    unloaded = {r["rnd"]: r for r in runs if r["mode"] == "none"}
    totals = [sum(u["t"][1:]) for u in unloaded.values()]
    spread = max(totals) / min(totals)
    resolved = spread <= bound
    # ATTACK_STRICT=0 reports the verdict against the bound without gating on it (the step then
    # fails above PATHOLOGY only): for a machine whose load the unloaded runs do not show.
    limit = bound if resolved and os.environ.get("ATTACK_STRICT", "1") != "0" else pathology
    print(f"{n} scans per run; unloaded mapper time {[round(t, 2) for t in totals]} s (scans 1-{n - 1}; CPU of the "
          f"mapper and the rest {[u['cpu'] for u in unloaded.values()]} s): they differ by {spread:.3f}x")
    if not resolved:
        print(f"NOT RESOLVED: the unloaded runs alone differ by more than the bound {bound} (the machine is busy "
              f"with other work); the medians are checked against {pathology} only")
    ok = True
    for name in ["slowloris", "sse-churn", "header-bomb"]:
        ratios = []
        for r in (x for x in runs if x["mode"] == name):
            w = max(r["first"], 1)  # scan 0 has nothing to match: no mapper work to time
            if w > n // 2:
                print(f"  {name} run {r['rnd']}: the attack was established only at scan {w} of {n}")
                ok = False
                continue
            before, after = unloaded[r["rnd"]], unloaded[r["rnd"] + 1]
            base = (sum(before["t"][w:]) + sum(after["t"][w:])) / 2
            t = sum(r["t"][w:])
            ratios.append(t / base)
            print(f"  {name} run {r['rnd']}: scans {w}-{n - 1}: {t:.2f} s vs {base:.2f} s unloaded (mean of "
                  f"{sum(before['t'][w:]):.2f}, {sum(after['t'][w:]):.2f}): ratio {t / base:.3f}; CPU of the mapper "
                  f"and the rest {r['cpu']:.2f} s vs {(before['cpu'] + after['cpu']) / 2:.2f} s, of the HTTP "
                  f"threads {r['http']:.2f} s; {r['said']}")
        if ratios:
            m = statistics.median(ratios)
            ok &= m <= limit
            verdict = ("met" if m <= bound else "MISSED") if resolved else (
                f"not resolved; {'within' if m <= pathology else 'ABOVE'} {pathology}")
            print(f"mapper time during {name} / unloaded: median {m:.3f} of {[round(x, 3) for x in ratios]} "
                  f"(bound {bound}: {verdict})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], float(sys.argv[2]), float(sys.argv[3])))
