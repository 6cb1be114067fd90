#!/usr/bin/env python3
"""Runs `sphlux bench sph` and `sphlux bench raycast` with two binaries in alternation (A B A B)
on the same idle machine and prints the machine-independent counts side by side (they must be
equal) and the times with their ratio.

    scripts/bench_compare.py BEFORE_BINARY AFTER_BINARY [--rounds 2]
"""
import json
import subprocess
import sys

SPH = ["bench", "sph", "--particles", "4000", "10000", "--steps", "10", "--json"]
RAYCAST = ["bench", "raycast", "--frames", "2", "--size", "240x135", "--json"]


def run(binary, args):
    out = subprocess.run([binary] + args, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def sph_counts(r):
    return [(row["particles"], row["boundary_particles"], row["steps"], round(row["avg_iterations"], 6),
             round(row["avg_dt_ms"], 6), round(row["max_density_ratio"], 6)) for row in r["rows"]]


def sph_times(r):
    return [row["steps_per_s"] for row in r["rows"]]


def rc_counts(r):
    return [(row["frame"], row["error_tolerance"], row["pairs"], row["non_empty_cells"], row["depth_cells"],
             row["samples"], row["particle_reads"], round(row["max_error"], 6)) for row in r["rows"]]


def rc_times(r):
    return [s["wall_ms"] for s in r["summary"]]


def main():
    a, b = sys.argv[1], sys.argv[2]
    rounds = int(sys.argv[sys.argv.index("--rounds") + 1]) if "--rounds" in sys.argv else 2
    results = {a: {"sph": [], "rc": []}, b: {"sph": [], "rc": []}}
    for _ in range(rounds):
        for binary in (a, b):
            results[binary]["sph"].append(run(binary, SPH))
            results[binary]["rc"].append(run(binary, RAYCAST))
    ok = True
    for kind, counts in (("sph", sph_counts), ("rc", rc_counts)):
        ca = [counts(r) for r in results[a][kind]]
        cb = [counts(r) for r in results[b][kind]]
        same = all(x == ca[0] for x in ca + cb)
        ok &= same
        print(f"{kind}: counts {'identical' if same else 'DIFFER'} across {2 * rounds} runs")
        if not same:
            print("  before:", ca)
            print("  after: ", cb)
        else:
            for row in ca[0]:
                print("  ", row)
    for kind, times, unit in (("sph", sph_times, "steps/s"), ("rc", rc_times, "wall ms per frame")):
        ta = [times(r) for r in results[a][kind]]
        tb = [times(r) for r in results[b][kind]]
        mean = lambda runs, i: sum(t[i] for t in runs) / len(runs)
        for i in range(len(ta[0])):
            ma, mb = mean(ta, i), mean(tb, i)
            print(f"{kind}[{i}] {unit}: before {ma:.2f} ({', '.join(f'{t[i]:.2f}' for t in ta)}), "
                  f"after {mb:.2f} ({', '.join(f'{t[i]:.2f}' for t in tb)}), after/before {mb / ma:.3f}")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
