#!/usr/bin/env python3
"""Whole-process time of `nngtl plan` on the case study, biased against nn
(issue 32: nn at most 50 ms slower per process), alternating, medians.

    python3 benches/scripts/nn_start.py [BINARY] [RUNS] [--models DIR]...

Each `--models DIR` adds an nn row planned with that models folder (for
comparing two exports of the same nets); without one, nn uses the models
embedded in the binary.
"""
import statistics
import subprocess
import sys
import time


def main(argv):
    args = list(argv)
    extra = []
    while "--models" in args:
        i = args.index("--models")
        extra.append(args[i + 1])
        del args[i:i + 2]
    binary = args[0] if args else "target/debug/nngtl"
    runs = int(args[1]) if len(args) > 1 else 10
    plan = [binary, "plan", "scenarios/case_study.toml", "--seed", "1", "--quiet", "--strategy"]
    cmds = {"biased": plan + ["biased"], "nn": plan + ["nn"]}
    for d in extra:
        cmds[f"nn --models {d}"] = plan + ["nn", "--models", d]
    times = {k: [] for k in cmds}
    for _ in range(runs):
        for k, c in cmds.items():
            t = time.perf_counter()
            subprocess.run(c, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
            times[k].append(time.perf_counter() - t)
    base = statistics.median(times["biased"])
    for k, v in times.items():
        m = statistics.median(v)
        print(f"{k}: median {1000 * m:.1f} ms (min {1000 * min(v):.1f}, max {1000 * max(v):.1f}; "
              f"{runs} runs), {1000 * (m - base):+.1f} ms against biased")


if __name__ == "__main__":
    main(sys.argv[1:])
