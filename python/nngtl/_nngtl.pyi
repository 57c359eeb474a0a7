"""Type stubs of nngtl's native module (see nngtl/__init__.py for the API)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple

__version__: str

class Error(Exception):
    """Every error of nngtl."""

class ScenarioError(Error):
    """A scenario that cannot be read or breaks a rule."""

class FormulaError(Error):
    """A malformed LTL formula."""

class PlanError(Error):
    """No plan: a budget used up, an unsatisfiable task, a plan that fails the check."""

class StrategyError(Error):
    """An unknown strategy, a bad setting, or a strategy whose sample() failed."""

class ModelError(Error):
    """Networks that are missing, corrupt or do not fit."""

class Scenario:
    @staticmethod
    def load(path: str) -> "Scenario": ...
    @staticmethod
    def from_toml(text: str, origin: str = "<string>") -> "Scenario": ...
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def formula(self) -> str: ...
    @property
    def path(self) -> Optional[str]: ...
    @property
    def origin(self) -> str: ...
    @property
    def bounds(self) -> Tuple[Tuple[float, float], Tuple[float, float]]: ...
    @property
    def start(self) -> Tuple[float, float]: ...
    @property
    def obstacles(self) -> List[List[Tuple[float, float]]]: ...
    @property
    def regions(self) -> List[Tuple[str, List[Tuple[float, float]]]]: ...

class SampleContext:
    """What the planner shows a Python strategy before each draw."""

    #: The tree's size.
    tree_size: int
    #: The tree's root.
    root: Tuple[float, float]
    #: "prefix", or "suffix_K".
    phase: str
    #: The tree's node count in each automaton state.
    state_counts: List[int]
    #: The cheapest node in an accepting state so far: (node, cost), or None.
    best_goal: Optional[Tuple[int, float]]
    #: A point drawn uniformly over the free space with the planner's generator.
    free_point: Tuple[float, float]
    #: A random.Random seeded from the planner's generator (deterministic).
    rng: Any
    #: bounds, start, regions (label -> bounding box), states, accepting, settings_json.
    problem: Dict[str, Any]

def translate(formula: str, exclusive: bool = False) -> Tuple[str, str, str]: ...
def check(scenario: Scenario, plan_json: str) -> Tuple[List[str], List[str]]: ...
def run_cli(
    args: Sequence[str], strategies: Sequence[Tuple[str, Any, Tuple[int, int, int]]] = ...
) -> None: ...
def read_log(path: str, strategy: str) -> List[Tuple[int, str]]: ...
def read_why(path: str, strategy: str) -> List[Tuple[int, str]]: ...
