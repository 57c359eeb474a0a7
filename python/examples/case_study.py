"""The case study from Python, as a notebook would run it: plan, check,
record, look at why a sample was drawn, then a strategy written in Python
beside biased and nn in one recording and one benchmark.

    python3 python/examples/case_study.py [OUT_DIR]
"""

import sys
from pathlib import Path

import numpy as np

import nngtl

ROOT = Path(__file__).resolve().parents[2]


class RegionBoxes:
    """Goal-biased sampling in Python: a fifth of the draws inside a region's box."""

    name = "py-boxes"
    color = (200, 80, 20)

    def sample(self, ctx):
        regions = ctx.problem["regions"]
        if regions and ctx.rng.random() < 0.2:
            label = sorted(regions)[ctx.rng.randrange(len(regions))]
            (x0, y0), (x1, y1) = regions[label]
            return np.array([x0 + ctx.rng.random() * (x1 - x0), y0 + ctx.rng.random() * (y1 - y0)]), f"inside {label}'s box"
        return ctx.free_point, "uniform over the free space"


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    sc = nngtl.Scenario.load(ROOT / "scenarios" / "case_study.toml")
    print(sc, "bounds", sc.bounds.tolist(), "regions", sorted(sc.regions))

    plan = nngtl.plan(sc, "biased", seed=1, record=out / "biased.rrd")
    print(f"biased: {len(plan.prefix)} prefix points, total cost {plan.total_cost:.4f}, "
          f"{plan.stats['total_iterations']} iterations")
    prefix_trace, cycle_trace = nngtl.check(sc, plan)
    print("labels along the prefix:", " ".join(prefix_trace), "| cycle:", " ".join(cycle_trace))
    print("why iteration 1 was drawn:\n" + nngtl.why(out / "biased.rrd", "biased", 1))

    best = nngtl.optimum(sc)
    print(f"optimum: total cost {best.total_cost:.4f} (biased's first plan: {plan.total_cost / best.total_cost:.2f}x)")

    nngtl.compare(sc, [RegionBoxes(), "biased", "nn"], record=out / "side_by_side.rrd", seed=2)
    for k, line in nngtl.headlines(out / "side_by_side.rrd", "py-boxes")[:3]:
        print(f"py-boxes #{k}: {line}")

    rows = nngtl.bench([RegionBoxes(), "biased", "nn"], instances=10, seed=913,
                       max_iterations=3000, out=out / "bench", ompl_log=out / "bench" / "ompl.log")
    for s in ["py-boxes", "biased", "nn"]:
        n = sorted(int(r["iterations"]) for r in rows if r["strategy"] == s and r["found"] == "true")
        found = sum(r["strategy"] == s and r["found"] == "true" for r in rows)
        print(f"bench {s:>9}: {found}/10 found, median iterations {n[len(n) // 2] if n else '-'}")
    print(f"recordings and the benchmark in {out}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("py-case-study"))
