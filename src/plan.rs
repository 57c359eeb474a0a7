//! The plan and its statistics, and the plan file of `shared/contracts.md`.
//!
//! May import: `buchi`, `workspace` (the README's code map; `tests/structure.rs` checks it).

use serde::{Deserialize, Serialize};

use crate::buchi::StateId;
use crate::workspace::Point;

/// A prefix-suffix plan `prefix . suffix^omega`.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Waypoints from the start to the prefix goal.
    pub prefix: Vec<Point>,
    /// The automaton state at each prefix waypoint.
    pub prefix_states: Vec<StateId>,
    /// The cycle: starts and ends at the last prefix point (a single point: stay there).
    pub suffix: Vec<Point>,
    /// The automaton state at each suffix waypoint.
    pub suffix_states: Vec<StateId>,
    /// Euclidean length of the prefix.
    pub prefix_cost: f64,
    /// Euclidean length of the suffix cycle.
    pub suffix_cost: f64,
    /// The prefix weight.
    pub lambda: f64,
    /// `lambda * prefix_cost + (1 - lambda) * suffix_cost`.
    pub total: f64,
}

/// Why a run stopped before the planner was done with it: one enum that
/// the plan file (`stats.stopped`), the recording and the benchmark's
/// outcome classes all read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum StopReason {
    /// A tree used up its iteration budget without what it grew for
    /// (no prefix goal, or no suffix cycle).
    IterationBudget {
        /// The budget of each tree (`max_iterations`, plus `--refine`).
        iterations: u64,
    },
    /// The wall-clock cap (`bench --time-cap`, `Termination::with_time_cap`).
    TimeCap {
        /// The cap, in seconds.
        seconds: f64,
    },
    /// The cap on the whole run's iterations (`--max-total-iterations`).
    TotalIterations {
        /// The cap.
        cap: u64,
    },
    /// An observer asked to stop (an interrupt, a debugger, a benchmark's timer).
    Observer {
        /// The observer's words.
        reason: String,
    },
    /// A condition of the caller's (`Termination::or`), with its text.
    Condition {
        /// The condition's words.
        reason: String,
    },
}

impl StopReason {
    /// The kind's name, as `stats.stopped.kind` and the benchmark write it.
    pub fn kind(&self) -> &'static str {
        match self {
            StopReason::IterationBudget { .. } => "iteration-budget",
            StopReason::TimeCap { .. } => "time-cap",
            StopReason::TotalIterations { .. } => "total-iterations",
            StopReason::Observer { .. } => "observer",
            StopReason::Condition { .. } => "condition",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::IterationBudget { iterations } => {
                write!(f, "the iteration budget of {iterations} per tree used up")
            }
            StopReason::TimeCap { seconds } => write!(f, "time cap of {seconds} s reached"),
            StopReason::TotalIterations { cap } => write!(
                f,
                "the run's cap of {cap} iterations reached (--max-total-iterations)"
            ),
            StopReason::Observer { reason } | StopReason::Condition { reason } => {
                f.write_str(reason)
            }
        }
    }
}

/// Reads `stats.stopped` as written now (an object with its `kind`) or as
/// plan files before the typed reasons wrote it (a sentence, read as a
/// [`StopReason::Condition`] with that text).
fn stop_reason<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<StopReason>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either {
        Typed(StopReason),
        Text(String),
    }
    Ok(Option::<Either>::deserialize(d)?.map(|e| match e {
        Either::Typed(r) => r,
        Either::Text(reason) => StopReason::Condition { reason },
    }))
}

/// Figures of one tree at its first goal (the paper's n, m, T).
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct TreeStats {
    /// Iterations until the first goal.
    pub iterations: u64,
    /// Tree size then.
    pub nodes: usize,
    /// Seconds taken (wall clock).
    pub seconds: f64,
}

/// Figures of a run.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PlanStats {
    /// Prefix tree at its first goal.
    pub prefix: TreeStats,
    /// The chosen suffix tree at its first goal.
    pub suffix: TreeStats,
    /// Iterations over all trees, refinement included.
    pub total_iterations: u64,
    /// Seconds spent running networks (NN strategy), outside the trees' times.
    pub inference_seconds: f64,
    /// The part of `inference_seconds` spent for the prefix tree (the
    /// benchmark's T to the first feasible prefix includes it).
    pub prefix_inference_seconds: f64,
    /// Iterations run past each tree's first goal (`--refine`), over all trees.
    pub refine_iterations: u64,
    /// Why the run ended before its budget when a termination condition (a
    /// time cap, `--max-total-iterations`) stopped it after a plan was
    /// found: the plan is then the cheapest found by then.
    pub stopped: Option<StopReason>,
}

/// The JSON plan file (`--plan-out`), as in `shared/contracts.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// Scenario name.
    pub scenario: String,
    /// The task.
    pub formula: String,
    /// Sampling strategy.
    pub strategy: String,
    /// Seed.
    pub seed: u64,
    /// Prefix waypoints `[x, y]`.
    pub prefix: Vec<[f64; 2]>,
    /// Suffix waypoints `[x, y]`.
    pub suffix: Vec<[f64; 2]>,
    /// Costs.
    pub cost: PlanCost,
    /// Statistics (optional when reading: `check` needs only the geometry and costs).
    #[serde(default)]
    pub stats: PlanFileStats,
}

/// The `cost` object of a plan file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanCost {
    /// Prefix length.
    pub prefix: f64,
    /// Suffix length.
    pub suffix: f64,
    /// Prefix weight.
    pub lambda: f64,
    /// Weighted total.
    pub total: f64,
}

/// The `stats` object of a plan file.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanFileStats {
    /// Prefix tree at its first feasible prefix.
    pub prefix: TreeStats,
    /// Suffix tree at its first feasible suffix.
    pub suffix: TreeStats,
    /// Iterations over all trees, refinement included.
    #[serde(default)]
    pub total_iterations: u64,
    /// Of those, the iterations run past each tree's first goal (`--refine`).
    #[serde(default)]
    pub refine_iterations: u64,
    /// Seconds spent in model inference (NN strategy), reported apart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inference_seconds: Option<f64>,
    /// Why the run stopped before its budget, the plan being the cheapest
    /// found by then (absent when it ran its budget).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "stop_reason"
    )]
    pub stopped: Option<StopReason>,
}

impl PlanFile {
    /// The plan file of a plan.
    pub fn new(
        scenario: &str,
        formula: &str,
        strategy: &str,
        seed: u64,
        plan: &Plan,
        stats: &PlanStats,
    ) -> PlanFile {
        let xy = |p: &Point| [p.x, p.y];
        PlanFile {
            scenario: scenario.to_string(),
            formula: formula.to_string(),
            strategy: strategy.to_string(),
            seed,
            prefix: plan.prefix.iter().map(xy).collect(),
            suffix: plan.suffix.iter().map(xy).collect(),
            cost: PlanCost {
                prefix: plan.prefix_cost,
                suffix: plan.suffix_cost,
                lambda: plan.lambda,
                total: plan.total,
            },
            stats: PlanFileStats {
                prefix: stats.prefix.clone(),
                suffix: stats.suffix.clone(),
                total_iterations: stats.total_iterations,
                refine_iterations: stats.refine_iterations,
                inference_seconds: (stats.inference_seconds > 0.0)
                    .then_some(stats.inference_seconds),
                stopped: stats.stopped.clone(),
            },
        }
    }

    /// The plan file without its wall-clock times, for comparing runs.
    pub fn without_times(&self) -> PlanFile {
        let mut f = self.clone();
        f.stats.prefix.seconds = 0.0;
        f.stats.suffix.seconds = 0.0;
        f
    }
}
