#!/usr/bin/env python3
"""Paired comparison of two bench arms, from `nngtl bench`'s runs.csv files.

    python3 benches/scripts/pairs.py RUNS_A ARM_A RUNS_B ARM_B [RUNS_A ARM_A RUNS_B ARM_B ...] [--key COLUMN]

Pairs the rows of ARM_A in RUNS_A and ARM_B in RUNS_B by (instance, repeat)
(the same instance and planner seed), keeping the pairs where both found a
plan, and prints for COLUMN (default `iterations`, first-prefix iterations):
the share of pairs where A needs fewer / more, the median of the per-pair
ratios A / B, and the ratios of the medians and of the means. Both files must
come from benches of the same `--instances`, `--seed` and `--repeats`.
"""
import csv
import statistics as st
import sys


def load(path, arm):
    rows = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            if r["strategy"] == arm and r["found"] == "true":
                rows[(r["instance"], r["repeat"])] = r
    return rows


def compare(pa, a, pb, b, key):
    A, B = load(pa, a), load(pb, b)
    ks = sorted(set(A) & set(B))
    if not ks:
        sys.exit(f"pairs.py: no pair of {a} in {pa} and {b} in {pb} with a plan on both sides")
    x = [float(A[k][key]) for k in ks]
    y = [float(B[k][key]) for k in ks]
    ratios = [u / v for u, v in zip(x, y) if v > 0]
    fewer = sum(u < v for u, v in zip(x, y)) / len(ks)
    more = sum(u > v for u, v in zip(x, y)) / len(ks)
    print(f"{a} ({pa}) vs {b} ({pb}), {key}, {len(ks)} pairs: A fewer on {fewer:.0%}, more on {more:.0%}; "
          f"median of the ratios {st.median(ratios):.3f}; medians {st.median(x):g} / {st.median(y):g} = "
          f"{st.median(x) / st.median(y):.3f}; means {st.mean(x):.2f} / {st.mean(y):.2f} = "
          f"{st.mean(x) / st.mean(y):.3f}")


def main(argv):
    key = "iterations"
    if "--key" in argv:
        i = argv.index("--key")
        key = argv[i + 1]
        argv = argv[:i] + argv[i + 2:]
    if not argv or len(argv) % 4:
        sys.exit(__doc__)
    for i in range(0, len(argv), 4):
        compare(*argv[i:i + 4], key)


if __name__ == "__main__":
    main(sys.argv[1:])
