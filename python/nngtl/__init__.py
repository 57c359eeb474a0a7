"""nngtl from Python: TL-RRT* planning for LTL robot tasks.

A small, typed API over the Rust crate. Scenarios, the LTL translation and
the plan check run in process. Planning, recording, comparing and
benchmarking run the ``nngtl`` command line's own code with the GIL
released, so they behave and fail as the CLI does, with the same messages.

>>> import nngtl
>>> sc = nngtl.Scenario.load("scenarios/case_study.toml")
>>> plan = nngtl.plan(sc, strategy="biased", seed=1)
>>> plan.prefix.shape[1]
2
>>> nngtl.check(sc, plan)  # doctest: +ELLIPSIS
(...)

A strategy written in Python is an object with a ``sample(context)``
method that returns a point ``(x, y)``, or ``((x, y), reason)``. The
reason becomes the iteration's headline in a recording. Pass the object
wherever a strategy name goes (see :class:`SampleContext`).
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _nngtl
from ._nngtl import (
    Error,
    FormulaError,
    ModelError,
    PlanError,
    SampleContext as _NativeContext,
    ScenarioError,
    StrategyError,
)

__version__: str = _nngtl.__version__

__all__ = [
    "ArgumentError",
    "Automaton",
    "Error",
    "FormulaError",
    "ModelError",
    "Plan",
    "PlanError",
    "SampleContext",
    "Scenario",
    "ScenarioError",
    "StrategyError",
    "bench",
    "check",
    "compare",
    "optimum",
    "plan",
    "reproduce",
    "translate",
    "headlines",
    "why",
]

#: What a draw's context is: see ``_nngtl.pyi``.
SampleContext = _NativeContext


class ArgumentError(Error, TypeError):
    """An argument of the wrong type or out of range (named in the message)."""


def _int(v: Any, what: str, least: int = 0) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise ArgumentError(f"{what}: expected an integer, got {type(v).__name__} {v!r}")
    if int(v) < least:
        raise ArgumentError(f"{what}: must be at least {least}, got {int(v)}")
    return int(v)

PathLike = Union[str, "os.PathLike[str]"]
Points = Union[Sequence[Sequence[float]], "np.ndarray"]


class Scenario:
    """A scenario: workspace, task and planner settings, checked as ``nngtl plan`` checks them.

    Make one with :meth:`load`, :meth:`from_toml` or :meth:`from_data`.
    """

    def __init__(self, native: "_nngtl.Scenario") -> None:
        self._native = native

    @classmethod
    def load(cls, path: PathLike) -> "Scenario":
        """Reads and checks a scenario file (TOML); raises ScenarioError naming the file and item."""
        return cls(_nngtl.Scenario.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, origin: str = "<string>") -> "Scenario":
        """Parses and checks scenario TOML; ``origin`` names it in messages."""
        return cls(_nngtl.Scenario.from_toml(text, origin))

    @classmethod
    def from_data(
        cls,
        *,
        formula: str,
        bounds: Points,
        start: Sequence[float],
        obstacles: Iterable[Points] = (),
        regions: Mapping[str, Points] = {},
        planner: Optional[Mapping[str, Any]] = None,
        samplers: Optional[Mapping[str, Mapping[str, Any]]] = None,
        name: str = "python",
    ) -> "Scenario":
        """A scenario from Python data (lists or numpy arrays).

        ``bounds`` is ``[[xmin, ymin], [xmax, ymax]]``; obstacles are polygons
        (vertex lists); ``regions`` maps each label to its polygon; ``planner``
        holds ``[planner]`` keys and ``samplers`` the strategies' tables
        (``{"biased": {"p_region": 0.2}}``). The same rules as a file's apply.
        """
        lines = [f"name = {_toml(name)}", f"formula = {_toml(formula)}", "", "[workspace]"]
        lines.append(f"bounds = {_toml(_points(bounds, 'bounds', 2))}")
        lines.append(f"start = {_toml(_point(start, 'start'))}")
        for k, poly in enumerate(obstacles):
            lines += ["", "[[workspace.obstacles]]", f"polygon = {_toml(_points(poly, f'obstacle {k}'))}"]
        for label, poly in regions.items():
            lines += [
                "",
                "[[workspace.regions]]",
                f"label = {_toml(label)}",
                f"polygon = {_toml(_points(poly, f'region {label}'))}",
            ]
        if planner:
            lines += ["", "[planner]"] + [f"{k} = {_toml(v)}" for k, v in planner.items()]
        for table, keys in (samplers or {}).items():
            lines += ["", f'[sampler."{table}"]'] + [f"{k} = {_toml(v)}" for k, v in keys.items()]
        return cls.from_toml("\n".join(lines) + "\n", f"<python scenario {name}>")

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._native.name

    @property
    def formula(self) -> str:
        """Its LTL task."""
        return self._native.formula

    @property
    def path(self) -> Optional[Path]:
        """The file it was read from, or None."""
        p = self._native.path
        return None if p is None else Path(p)

    @property
    def bounds(self) -> np.ndarray:
        """``[[xmin, ymin], [xmax, ymax]]``."""
        return np.asarray(self._native.bounds, dtype=float)

    @property
    def start(self) -> np.ndarray:
        """The start point."""
        return np.asarray(self._native.start, dtype=float)

    @property
    def obstacles(self) -> List[np.ndarray]:
        """Each obstacle's vertices, shape (N, 2)."""
        return [np.asarray(o, dtype=float) for o in self._native.obstacles]

    @property
    def regions(self) -> Dict[str, np.ndarray]:
        """Each region's vertices by label, shape (N, 2)."""
        return {label: np.asarray(v, dtype=float) for label, v in self._native.regions}

    def to_toml(self) -> str:
        """The scenario as TOML."""
        return self._native.to_toml()

    def __repr__(self) -> str:
        return f"Scenario(name={self.name!r}, formula={self.formula!r})"


@dataclass(frozen=True)
class Plan:
    """A plan: the prefix from the start and the suffix cycle, as in the plan file."""

    #: The prefix's points, shape (N, 2).
    prefix: np.ndarray
    #: The suffix cycle's points, shape (M, 2) (its last point closes the cycle).
    suffix: np.ndarray
    #: The automaton state at each prefix point (when the file says).
    prefix_states: List[int]
    #: The prefix's length.
    prefix_cost: float
    #: The suffix's length.
    suffix_cost: float
    #: ``lambda * prefix_cost + (1 - lambda) * suffix_cost``.
    total_cost: float
    #: The strategy that planned it.
    strategy: str
    #: The planner's seed.
    seed: int
    #: Iterations, nodes and seconds, as the plan file's ``stats``.
    stats: Dict[str, Any] = field(default_factory=dict)
    #: The plan file's JSON text (``nngtl check`` reads it).
    json: str = ""

    @classmethod
    def from_json(cls, text: str) -> "Plan":
        """A plan from a plan file's JSON text."""
        d = json.loads(text)
        cost = d.get("cost", {})
        return cls(
            prefix=np.asarray(d.get("prefix", []), dtype=float).reshape(-1, 2),
            suffix=np.asarray(d.get("suffix", []), dtype=float).reshape(-1, 2),
            prefix_states=list(d.get("prefix_states", [])),
            prefix_cost=float(cost.get("prefix", math.nan)),
            suffix_cost=float(cost.get("suffix", math.nan)),
            total_cost=float(cost.get("total", math.nan)),
            strategy=str(d.get("strategy", "")),
            seed=int(d.get("seed", 0)),
            stats=dict(d.get("stats", {})),
            json=text,
        )


@dataclass(frozen=True)
class Automaton:
    """A formula's Büchi automaton."""

    #: The atomic propositions, in letter-bit order.
    propositions: List[str]
    #: The initial state.
    initial: int
    #: Each state: id, name, initial, accepting, edges (to, guard, label).
    states: List[Dict[str, Any]]
    #: The accepting states' ids.
    accepting: List[int]
    #: Every edge as (from, to, guard).
    edges: List[Tuple[int, int, str]]
    #: HOA v1 text (Spot, Owl and ``nngtl plan --automaton`` read it).
    hoa: str
    #: Graphviz DOT text.
    dot: str


def translate(formula: str, exclusive: bool = False) -> Automaton:
    """The Büchi automaton of an LTL formula (both syntaxes, no next); raises FormulaError with the position."""
    text, hoa, dot = _nngtl.translate(formula, exclusive)
    d = json.loads(text)
    states = d["states"]
    edges = [(s["id"], e["to"], e["guard"]) for s in states for e in s["edges"]]
    return Automaton(
        propositions=list(d["propositions"]),
        initial=int(d["initial"]),
        states=states,
        accepting=[s["id"] for s in states if s["accepting"]],
        edges=edges,
        hoa=hoa,
        dot=dot,
    )


def check(scenario: Scenario, plan: Union[Plan, str]) -> Tuple[List[str], List[str]]:
    """Checks a plan against the scenario, independently of the planner.

    Returns the label traces it read (prefix, cycle); raises PlanError if the
    plan crosses an obstacle, breaks the transition rule or misses the task.
    """
    text = plan.json if isinstance(plan, Plan) else plan
    prefix, cycle = _nngtl.check(scenario._native, text)
    return list(prefix), list(cycle)


StrategyLike = Union[str, Any]


def plan(
    scenario: Scenario,
    strategy: StrategyLike = "biased",
    *,
    seed: int = 1,
    refine: int = 0,
    max_iterations: Optional[int] = None,
    settings: Optional[Mapping[str, Any]] = None,
    record: Optional[PathLike] = None,
    models: Optional[PathLike] = None,
) -> Plan:
    """Plans the scenario's task; the cheapest prefix-suffix plan found.

    ``strategy`` is a registered name (``uniform``, ``biased``, ``nn``, an
    ablation arm) or an object with ``sample(context)``. ``settings`` maps
    ``"STRATEGY.KEY"`` (or ``"planner.KEY"``) to a value, as ``--set`` does.
    ``record`` writes a Rerun recording of every iteration. Raises PlanError
    when no plan is found (a budget used up, an unsatisfiable task).
    """
    with tempfile.TemporaryDirectory(prefix="nngtl-") as tmp:
        out = Path(tmp) / "plan.json"
        names, extra = _strategies([strategy])
        args = ["plan", _scenario_file(scenario, tmp), "--strategy", names[0]]
        args += ["--seed", str(_int(seed, "seed")), "--refine", str(_int(refine, "refine"))]
        args += ["--quiet", "--plan-out", str(out)]
        args += _common(max_iterations, settings, models)
        if record is not None:
            args += ["--record", os.fspath(record)]
        _nngtl.run_cli(args, extra)
        return Plan.from_json(out.read_text())


def optimum(scenario: Scenario) -> Plan:
    """The cheapest plan under the planner's own transition rule (``nngtl optimum``)."""
    with tempfile.TemporaryDirectory(prefix="nngtl-") as tmp:
        out = Path(tmp) / "optimum.json"
        _nngtl.run_cli(["optimum", _scenario_file(scenario, tmp), "--plan-out", str(out)])
        return Plan.from_json(out.read_text())


def compare(
    scenario: Scenario,
    strategies: Sequence[StrategyLike] = ("uniform", "biased", "nn"),
    *,
    record: PathLike,
    seed: int = 1,
    refine: int = 0,
    max_iterations: Optional[int] = None,
    settings: Optional[Mapping[str, Any]] = None,
    models: Optional[PathLike] = None,
) -> Path:
    """Runs several strategies (names or Python objects) into one recording, side by side; its path."""
    with tempfile.TemporaryDirectory(prefix="nngtl-") as tmp:
        names, extra = _strategies(strategies)
        args = ["compare", _scenario_file(scenario, tmp), "--strategies", ",".join(names)]
        args += ["--seed", str(_int(seed, "seed")), "--refine", str(_int(refine, "refine"))]
        args += ["--record", os.fspath(record)]
        args += _common(max_iterations, settings, models)
        _nngtl.run_cli(args, extra)
    return Path(record)


def reproduce(recording: PathLike, strategies: Sequence[Any] = (), models: Optional[PathLike] = None) -> None:
    """Reruns the planner from what a recording holds; raises PlanError if a plan differs.

    A recording of a Python strategy needs the same object again (``strategies``).
    """
    _, extra = _strategies(strategies)
    args = ["reproduce", os.fspath(recording)]
    if models is not None:
        args += ["--models", os.fspath(models)]
    _nngtl.run_cli(args, extra)


def bench(
    strategies: Sequence[StrategyLike] = ("uniform", "biased", "nn"),
    *,
    instances: int = 20,
    seed: int = 0,
    repeats: int = 1,
    max_iterations: int = 10_000,
    anytime_instances: int = 0,
    anytime_iterations: int = 5000,
    threads: int = 1,
    out: Optional[PathLike] = None,
    ompl_log: Optional[PathLike] = None,
    settings: Optional[Mapping[str, Any]] = None,
    models: Optional[PathLike] = None,
) -> List[Dict[str, str]]:
    """Table I on generated unseen instances (``nngtl bench``): the rows of ``runs.csv``.

    ``out`` keeps every output (``runs.csv``, ``summary.json``, plots);
    ``ompl_log`` also writes OMPL's benchmark log. Python strategies run on
    one thread (they hold the GIL while they draw).
    """
    names, extra = _strategies(strategies)
    with tempfile.TemporaryDirectory(prefix="nngtl-") as tmp:
        folder = Path(out) if out is not None else Path(tmp) / "bench"
        args = ["bench", "--instances", str(_int(instances, "instances", 1))]
        args += ["--seed", str(_int(seed, "seed")), "--strategies", ",".join(names)]
        args += ["--repeats", str(_int(repeats, "repeats", 1))]
        args += ["--max-iterations", str(_int(max_iterations, "max_iterations", 1))]
        args += ["--anytime-instances", str(_int(anytime_instances, "anytime_instances"))]
        args += ["--anytime-iterations", str(_int(anytime_iterations, "anytime_iterations", 1))]
        args += ["--threads", str(1 if extra else _int(threads, "threads")), "--out", str(folder)]
        if ompl_log is not None:
            args += ["--ompl-log", os.fspath(ompl_log)]
        args += _common(None, settings, models)
        _nngtl.run_cli(args, extra)
        with open(folder / "runs.csv", newline="") as f:
            return list(csv.DictReader(f))


def headlines(recording: PathLike, strategy: str) -> List[Tuple[int, str]]:
    """A recording's text log of one strategy's run: (iteration, line), each
    iteration's headline (why its sample was drawn, what it added) among them."""
    return [(int(k), str(t)) for k, t in _nngtl.read_log(os.fspath(recording), strategy)]


def why(recording: PathLike, strategy: str, iteration: int) -> str:
    """Why a recorded run drew the sample of ``iteration``: the recording's
    "this iteration" page (Markdown), step by step; raises Error if the
    recording has no page for it."""
    pages = dict(_nngtl.read_why(os.fspath(recording), strategy))
    if iteration not in pages:
        known = sorted(pages)
        span = f"{known[0]}..{known[-1]}" if known else "none"
        raise Error(f"{os.fspath(recording)}: no page for {strategy} at iteration {iteration} (pages: {span})")
    return pages[iteration]


# ----------------------------------------------------------------- helpers

#: The colour of a Python strategy without a ``color`` attribute.
_DEFAULT_COLOR = (255, 127, 14)


def _strategies(strategies: Iterable[StrategyLike]) -> Tuple[List[str], List[Tuple[str, Any, Tuple[int, int, int]]]]:
    """Names for the command line, and the Python strategies to register."""
    names: List[str] = []
    extra: List[Tuple[str, Any, Tuple[int, int, int]]] = []
    for s in strategies:
        if isinstance(s, str):
            names.append(s)
            continue
        if not callable(getattr(s, "sample", None)):
            raise StrategyError(f"{s!r} is neither a strategy's name nor an object with a sample(context) method")
        name = getattr(s, "name", None) or _kebab(type(s).__name__)
        if not isinstance(name, str) or not re.fullmatch(r"[a-z0-9][a-z0-9_-]*", name):
            raise StrategyError(f"strategy name {name!r}: lower-case letters, digits, '-' and '_' only")
        color = tuple(int(c) for c in getattr(s, "color", _DEFAULT_COLOR))
        if len(color) != 3 or not all(0 <= c <= 255 for c in color):
            raise StrategyError(f"strategy {name!r}: color must be three numbers in 0..255, not {color!r}")
        if name not in [e[0] for e in extra]:
            extra.append((name, _Adapter(s, name), color))  # type: ignore[arg-type]
        names.append(name)
    return names, extra


class _Adapter:
    """Reads what a Python strategy's ``sample`` returns: numpy arrays and lists as points."""

    def __init__(self, inner: Any, name: str) -> None:
        self.inner = inner
        self.name = name

    def sample(self, context: SampleContext) -> Tuple[float, float, str]:
        out = self.inner.sample(context)
        reason = ""
        if isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], str):
            out, reason = out
        elif isinstance(out, tuple) and len(out) == 3 and isinstance(out[2], str):
            out, reason = out[:2], out[2]
        try:
            p = np.asarray(out, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            return out  # the native side names what came back
        if p.shape != (2,):
            return out
        return float(p[0]), float(p[1]), reason


def _kebab(s: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "-", s).lower()


def _scenario_file(scenario: Scenario, tmp: str) -> str:
    """The scenario's file: its own, else its TOML written under ``tmp``."""
    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"expected an nngtl.Scenario, got {type(scenario).__name__}")
    if scenario.path is not None:
        return os.fspath(scenario.path)
    name = re.sub(r"[^A-Za-z0-9_.-]", "_", scenario.name) or "scenario"
    path = Path(tmp) / f"{name}.toml"
    path.write_text(scenario.to_toml())
    return str(path)


def _common(
    max_iterations: Optional[int], settings: Optional[Mapping[str, Any]], models: Optional[PathLike]
) -> List[str]:
    args: List[str] = []
    if max_iterations is not None:
        args += ["--max-iterations", str(_int(max_iterations, "max_iterations", 1))]
    for key, value in (settings or {}).items():
        if not isinstance(key, str) or "." not in key:
            raise ArgumentError(f"settings: {key!r} is not 'STRATEGY.KEY' or 'planner.KEY'")
        args += ["--set", f"{key}={_toml(value)}"]
    if models is not None:
        args += ["--models", os.fspath(models)]
    return args


def _point(p: Sequence[float], what: str) -> List[float]:
    a = np.asarray(p, dtype=float).reshape(-1)
    if a.shape != (2,):
        raise ScenarioError(f"{what}: expected a point (x, y), got shape {a.shape}")
    return [float(a[0]), float(a[1])]


def _points(ps: Points, what: str, n: Optional[int] = None) -> List[List[float]]:
    a = np.asarray(ps, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2 or (n is not None and a.shape[0] != n):
        want = f"{n} points" if n else "points"
        raise ScenarioError(f"{what}: expected {want} of shape (N, 2), got shape {a.shape}")
    return [[float(x), float(y)] for x, y in a]


def _toml(v: Any) -> str:
    """A TOML value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    raise ScenarioError(f"cannot write {v!r} ({type(v).__name__}) as a TOML value")
