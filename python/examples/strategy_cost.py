"""What a strategy written in Python costs per iteration against a Rust one.

Both draw uniformly over the free space: Rust's `uniform`, and a Python
object that returns the context's `free_point` (the same distribution; the
draws differ, as the context also seeds its `rng` from the planner's
generator). Each is timed on
the case study refining for N iterations after its first plan, three runs
each, alternating; the time per iteration is the slope between N = 2,000
and N = 12,000 (the process's fixed costs cancel).

    python3 python/examples/strategy_cost.py
"""

import statistics
import time
from pathlib import Path

import nngtl

ROOT = Path(__file__).resolve().parents[2]


class PyUniform:
    """Uniform over the free space, from Python."""

    name = "py-uniform"

    def sample(self, ctx):
        return ctx.free_point, "uniform over the free space"


def timed(sc, strategy, refine):
    t0 = time.perf_counter()
    p = nngtl.plan(sc, strategy, seed=1, refine=refine)
    return time.perf_counter() - t0, p


def main():
    sc = nngtl.Scenario.load(ROOT / "scenarios" / "case_study.toml")
    lo, hi = 2000, 12000
    runs = {"uniform": {lo: [], hi: []}, "py-uniform": {lo: [], hi: []}}
    plans = {}
    for _ in range(3):
        for name, strategy in [("uniform", "uniform"), ("py-uniform", PyUniform())]:
            for n in (lo, hi):
                secs, p = timed(sc, strategy, n)
                runs[name][n].append(secs)
                plans[(name, n)] = p
    per = {}
    for name, by_n in runs.items():
        its = plans[(name, hi)].stats["total_iterations"] - plans[(name, lo)].stats["total_iterations"]
        slope = (statistics.median(by_n[hi]) - statistics.median(by_n[lo])) / its
        per[name] = slope
        print(f"{name:>10}: {slope * 1e6:7.2f} us per iteration "
              f"(median of 3 at N = {lo} and {hi}; {its} iterations apart)")
    print(f"the Python call costs {(per['py-uniform'] - per['uniform']) * 1e6:.2f} us per iteration "
          f"({per['py-uniform'] / per['uniform']:.2f}x uniform's iteration)")


if __name__ == "__main__":
    main()
