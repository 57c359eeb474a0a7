//! When a run stops, apart from the planner's own structure: the iteration
//! budgets of every tree ([`Budget`], which recordings store) and further
//! conditions checked before every iteration (a wall-clock cap, a cap on
//! the whole run's iterations, any test of the caller's), composed into one
//! [`Termination`] as OMPL composes `PlannerTerminationCondition`s. An
//! observer can stop a run too, from any event ([`super::Observer`]).

use std::time::Duration;

pub use crate::plan::StopReason;
use crate::problem::PlannerConfig;
use crate::tree::Phase;

/// How long to grow each tree: the iteration budgets of a run (as
/// recordings store them, too).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Budget {
    /// Iteration budget of each tree.
    pub max_iterations: u64,
    /// Iterations to keep growing each tree after its first goal (`--refine`).
    pub refine: u64,
    /// Suffix trees to grow at most (one per prefix goal, cheapest prefix first).
    pub max_suffix_trees: usize,
}

impl Budget {
    /// The budget of a scenario's `[planner]` table, first-feasible.
    pub fn from_config(cfg: &PlannerConfig) -> Budget {
        Budget {
            max_iterations: cfg.max_iterations as u64,
            refine: 0,
            max_suffix_trees: cfg.max_suffix_trees,
        }
    }
}

/// Where a run is, as termination conditions see it before each iteration.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// The tree growing.
    pub phase: Phase,
    /// Iterations of the whole run so far.
    pub iteration: u64,
    /// Iterations of this tree so far.
    pub tree_iterations: u64,
    /// Wall-clock time since the run started.
    pub elapsed: Duration,
}

/// A condition of the caller's: `Some(reason)` stops the run.
type Condition = Box<dyn FnMut(&Progress) -> Option<String> + Send>;

/// Everything that ends a run: the trees' [`Budget`], and any of a time cap,
/// a cap on the run's iterations, and conditions of the caller's (the
/// first that holds stops the run with
/// [`PlanError::Stopped`](super::PlanError::Stopped)).
pub struct Termination {
    /// The trees' iteration budgets.
    pub budget: Budget,
    /// Stop once the run has taken this long (wall clock: runs it stops are
    /// not reproducible).
    pub time_cap: Option<Duration>,
    /// Stop before the run's iteration number exceeds this.
    pub max_total_iterations: Option<u64>,
    conditions: Vec<Condition>,
}

impl std::fmt::Debug for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Termination")
            .field("budget", &self.budget)
            .field("time_cap", &self.time_cap)
            .field("max_total_iterations", &self.max_total_iterations)
            .field("conditions", &self.conditions.len())
            .finish()
    }
}

impl From<Budget> for Termination {
    fn from(budget: Budget) -> Termination {
        Termination {
            budget,
            time_cap: None,
            max_total_iterations: None,
            conditions: Vec::new(),
        }
    }
}

impl Termination {
    /// Also stop after `cap` of wall-clock time.
    pub fn with_time_cap(mut self, cap: Duration) -> Termination {
        self.time_cap = Some(cap);
        self
    }

    /// Also stop once the whole run has done `n` iterations.
    pub fn with_max_total_iterations(mut self, n: u64) -> Termination {
        self.max_total_iterations = Some(n);
        self
    }

    /// Also stop when `condition` says so (checked before every iteration).
    pub fn or(
        mut self,
        condition: impl FnMut(&Progress) -> Option<String> + Send + 'static,
    ) -> Termination {
        self.conditions.push(Box::new(condition));
        self
    }

    /// Whether anything besides the budget can stop the run (else the
    /// planner skips [`Termination::check`], and reads no clock).
    pub fn has_conditions(&self) -> bool {
        self.time_cap.is_some()
            || self.max_total_iterations.is_some()
            || !self.conditions.is_empty()
    }

    /// Before an iteration: the reason to stop now, if any.
    pub fn check(&mut self, p: &Progress) -> Option<StopReason> {
        if let Some(cap) = self.time_cap
            && p.elapsed > cap
        {
            return Some(StopReason::TimeCap {
                seconds: cap.as_secs_f64(),
            });
        }
        if let Some(cap) = self.max_total_iterations
            && p.iteration >= cap
        {
            return Some(StopReason::TotalIterations { cap });
        }
        self.conditions
            .iter_mut()
            .find_map(|c| c(p))
            .map(|reason| StopReason::Condition { reason })
    }
}
