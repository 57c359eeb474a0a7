"""The Python package: scenarios, planning, the check, the translation,
recordings, a strategy written in Python beside biased and nn (plan,
compare, bench, reproduce), and bad input raised as nngtl.Error's
subclasses with the CLI's messages."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nngtl

ROOT = Path(__file__).resolve().parents[2]
CASE = ROOT / "scenarios" / "case_study.toml"


@pytest.fixture(scope="module")
def case():
    return nngtl.Scenario.load(CASE)


class RegionBoxes:
    """A goal-biased strategy written in Python: a fifth of the draws inside a region's box."""

    name = "py-boxes"
    color = (200, 80, 20)

    def __init__(self):
        self.calls = 0

    def sample(self, ctx):
        self.calls += 1
        regions = ctx.problem["regions"]
        if regions and ctx.rng.random() < 0.2:
            label = sorted(regions)[ctx.rng.randrange(len(regions))]
            (x0, y0), (x1, y1) = regions[label]
            x = x0 + ctx.rng.random() * (x1 - x0)
            y = y0 + ctx.rng.random() * (y1 - y0)
            return np.array([x, y]), f"inside {label}'s box"
        return ctx.free_point, "uniform over the free space"


def test_a_scenario_loads_and_plans_and_the_plan_checks(case):
    assert case.name == "case-study"
    assert case.bounds.shape == (2, 2)
    assert set(case.regions) == {"l1", "l2", "l3"}
    p = nngtl.plan(case, "biased", seed=1)
    assert p.prefix.ndim == 2 and p.prefix.shape[1] == 2
    assert np.allclose(p.prefix[0], case.start)
    assert p.strategy == "biased" and p.seed == 1
    assert p.total_cost == pytest.approx(0.2 * p.prefix_cost + 0.8 * p.suffix_cost)
    prefix_trace, cycle_trace = nngtl.check(case, p)
    assert "{l2}" in prefix_trace and cycle_trace
    # Deterministic: the same seed, the same plan.
    again = nngtl.plan(case, "biased", seed=1)
    assert np.array_equal(p.prefix, again.prefix)


def test_the_same_plan_as_the_command_line(case, tmp_path):
    out = tmp_path / "cli.json"
    subprocess.run(
        [str(ROOT / "target" / "debug" / "nngtl"), "plan", str(CASE), "--strategy", "biased",
         "--seed", "3", "--quiet", "--plan-out", str(out)],
        check=True,
    )
    cli = json.loads(out.read_text())
    py = nngtl.plan(case, "biased", seed=3)
    assert np.allclose(py.prefix, np.asarray(cli["prefix"]))
    assert py.total_cost == cli["cost"]["total"]


def test_a_scenario_from_python_data():
    sc = nngtl.Scenario.from_data(
        formula="<> a && <> b",
        bounds=np.array([[0.0, 0.0], [2.0, 1.0]]),
        start=[0.1, 0.1],
        obstacles=[[[0.9, 0.0], [1.1, 0.0], [1.1, 0.7], [0.9, 0.7]]],
        regions={"a": [[0.2, 0.7], [0.4, 0.7], [0.4, 0.9], [0.2, 0.9]],
                 "b": [[1.6, 0.1], [1.8, 0.1], [1.8, 0.3], [1.6, 0.3]]},
        planner={"max_iterations": 6000},
        samplers={"biased": {"y_rand": 0.7}},
        name="two-rooms",
    )
    assert sc.name == "two-rooms"
    p = nngtl.plan(sc, "biased", seed=2)
    nngtl.check(sc, p)
    # The strategy's table reached it: a bad value is refused by name.
    bad = nngtl.Scenario.from_data(
        formula="<> a", bounds=[[0, 0], [1, 1]], start=[0.1, 0.1],
        regions={"a": [[0.5, 0.5], [0.6, 0.5], [0.6, 0.6], [0.5, 0.6]]},
        samplers={"biased": {"y_rand": 3.0}},
    )
    with pytest.raises(nngtl.StrategyError, match=r"\[sampler.biased\] y_rand"):
        nngtl.plan(bad, "biased")


def test_translate_and_optimum(case):
    a = nngtl.translate("[]<> l1 && (!l1 U l2) && <> l3")
    assert a.accepting and a.hoa.startswith("HOA: v1") and "digraph" in a.dot
    assert all(0 <= f < len(a.states) and 0 <= t < len(a.states) for f, t, _ in a.edges)
    best = nngtl.optimum(case)
    p = nngtl.plan(case, "biased", seed=1)
    assert best.prefix_cost <= p.prefix_cost + 1e-9


def test_a_python_strategy_plans_deterministically_and_says_why(case, tmp_path):
    s = RegionBoxes()
    p = nngtl.plan(case, s, seed=4, record=tmp_path / "py.rrd")
    assert s.calls >= p.stats["total_iterations"] > 0
    assert p.strategy == "py-boxes"
    nngtl.check(case, p)
    q = nngtl.plan(case, RegionBoxes(), seed=4)
    assert np.array_equal(p.prefix, q.prefix)
    assert (tmp_path / "py.rrd").stat().st_size > 10_000


def test_a_python_strategy_beside_biased_and_nn_in_one_recording(case, tmp_path):
    rec = tmp_path / "side_by_side.rrd"
    nngtl.compare(case, [RegionBoxes(), "biased", "nn"], record=rec, seed=2)
    for s in ["py-boxes", "biased", "nn"]:
        assert nngtl.headlines(rec, s), s
    # Every run planned again from the recording, the Python one with its object:
    nngtl.reproduce(rec, strategies=[RegionBoxes()])
    with pytest.raises(nngtl.StrategyError, match="py-boxes"):
        nngtl.reproduce(rec)


def test_the_reason_is_the_iterations_headline(case, tmp_path):
    rec = tmp_path / "headline.rrd"
    nngtl.compare(case, [RegionBoxes(), "biased"], record=rec, seed=2)
    lines = [t for _, t in nngtl.headlines(rec, "py-boxes")]
    assert any("inside l" in t and "box" in t for t in lines), lines[:5]
    assert any("uniform over the free space" in t for t in lines)
    page = nngtl.why(rec, "py-boxes", 1)
    assert "Python strategy" in page
    assert nngtl.headlines(rec, "biased")
    with pytest.raises(nngtl.Error, match="no page"):
        nngtl.why(rec, "py-boxes", 10**9)


def test_a_python_strategy_in_the_benchmark(tmp_path):
    log = tmp_path / "ompl.log"
    rows = nngtl.bench([RegionBoxes(), "biased", "nn"], instances=3, seed=913,
                       max_iterations=3000, out=tmp_path / "b", ompl_log=log)
    strategies = {r["strategy"] for r in rows}
    assert strategies == {"py-boxes", "biased", "nn"}
    assert sum(r["strategy"] == "py-boxes" for r in rows) == 3
    assert "py-boxes" in log.read_text()


def test_bad_input_raises_named_errors(case, tmp_path):
    with pytest.raises(nngtl.ScenarioError, match="no-such.toml"):
        nngtl.Scenario.load(tmp_path / "no-such.toml")
    with pytest.raises(nngtl.ScenarioError, match="workspace"):
        nngtl.Scenario.from_toml("formula = '<> a'\n", "mine.toml")
    with pytest.raises(nngtl.ScenarioError, match="bounds"):
        nngtl.Scenario.from_data(formula="<> a", bounds=[0, 1], start=[0, 0])
    with pytest.raises(nngtl.FormulaError, match="column"):
        nngtl.translate("[]<> (l1 &&")
    with pytest.raises(nngtl.StrategyError, match="bised"):
        nngtl.plan(case, "bised")
    with pytest.raises(nngtl.StrategyError, match="sample"):
        nngtl.plan(case, object())

    class Raises:
        name = "raises"

        def sample(self, ctx):
            raise ValueError("no idea where to go")

    with pytest.raises(nngtl.StrategyError, match="ValueError: no idea where to go"):
        nngtl.plan(case, Raises())

    class Outside:
        name = "outside"

        def sample(self, ctx):
            return (5.0, 5.0)

    with pytest.raises(nngtl.StrategyError, match="outside the workspace"):
        nngtl.plan(case, Outside())

    class NotAPoint:
        name = "not-a-point"

        def sample(self, ctx):
            return "north"

    with pytest.raises(nngtl.StrategyError, match="not \\(x, y\\)"):
        nngtl.plan(case, NotAPoint())
    with pytest.raises(nngtl.PlanError, match="no feasible prefix"):
        nngtl.plan(case, "uniform", max_iterations=3)
    assert issubclass(nngtl.PlanError, nngtl.Error)
    with pytest.raises(nngtl.ArgumentError, match="seed: expected an integer"):
        nngtl.plan(case, "biased", seed="one")
    with pytest.raises(TypeError):
        nngtl.plan(case, "biased", refine=1.5)
    with pytest.raises(nngtl.ArgumentError, match="instances: must be at least 1"):
        nngtl.bench(["uniform"], instances=0)
    with pytest.raises(nngtl.ArgumentError, match="STRATEGY.KEY"):
        nngtl.plan(case, "biased", settings={"alpha": 0.5})
    with pytest.raises(nngtl.ScenarioError, match="expected an nngtl.Scenario"):
        nngtl.plan("scenarios/case_study.toml")
    # The interpreter is still fine.
    assert nngtl.plan(case, "biased", seed=1).prefix.size


def test_the_gil_is_released_while_planning(case):
    import threading
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        nngtl.plan(case, "uniform", seed=1, refine=20000)
    finally:
        stop.set()
        t.join()
    assert len(ticks) > 5


def test_the_typed_api_ships_its_stubs():
    pkg = Path(nngtl.__file__).parent
    assert (pkg / "py.typed").exists() and (pkg / "_nngtl.pyi").exists()
    assert sys.version_info >= (3, 9)


def test_a_python_strategy_is_let_go_after_its_call(case):
    import gc
    import weakref

    s = RegionBoxes()
    alive = weakref.ref(s)
    nngtl.plan(case, s, seed=1)
    del s
    gc.collect()
    assert alive() is None, "the planner kept the strategy object"
