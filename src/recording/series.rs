//! The time series of a run (`<S>/stats/...`: the tree size, its steps to
//! the goal, the growing tree's best goal cost, the milliseconds per
//! iteration, the best plan's cost) and its checkpoints
//! (`meta/runs/<S>/checkpoint`: up to where the file is whole).

use std::sync::Arc;
use std::time::Duration;

use rerun::{ComponentDescriptor, EntityPath, SerializedComponentBatch};

use super::paths::{Entities, Stat, phase_name};
use super::scene;
use super::writer::Writer;
use crate::planner::observer::IterationDone;
use crate::tree::Phase;

/// `stats/iteration_ms` is the mean of this many iterations.
pub(crate) const MS_WINDOW: u32 = 10;

/// The series' paths and running state.
#[derive(Debug)]
pub(crate) struct Series {
    strategy: String,
    paths: Entities,
    tree_size: EntityPath,
    goal_distance: EntityPath,
    iteration_ms: EntityPath,
    plan_cost_path: EntityPath,
    checkpoint_path: EntityPath,
    /// The growing tree's best-goal-cost series (`<S>/stats/best_cost/<phase>`).
    best_cost: Option<EntityPath>,
    /// Milliseconds and iterations since `stats/iteration_ms` was last logged.
    ms: (f64, u32),
    /// The best plan's cost so far, and the iteration it was last logged at:
    /// re-logged every iteration, a step line from the first plan on.
    plan_cost: Option<(f64, u64)>,
    checkpoints_off: bool,
}

impl Series {
    /// The series of the run whose entities are `paths`.
    pub fn new(paths: &Entities) -> Series {
        Series {
            strategy: paths.strategy.clone(),
            paths: paths.clone(),
            tree_size: EntityPath::from(paths.stat(Stat::TreeSize)),
            goal_distance: EntityPath::from(paths.stat(Stat::GoalDistance)),
            iteration_ms: EntityPath::from(paths.stat(Stat::IterationMs)),
            plan_cost_path: EntityPath::from(paths.stat(Stat::PlanCost)),
            checkpoint_path: EntityPath::from(paths.checkpoint.as_str()),
            best_cost: None,
            ms: (0.0, 0),
            plan_cost: None,
            checkpoints_off: false,
        }
    }

    /// Logs the tree size.
    pub fn tree_size(&self, w: &Writer, size: usize) {
        w.scalar(&self.tree_size, size as f64);
    }

    /// A tree starts: its own best-goal-cost series (one per tree, so that a
    /// new tree's series never joins the previous tree's) and the cost
    /// plots from its first iteration on (a value without a point, NaN,
    /// while the costs are not known); its steps to the goal from its root on.
    pub fn tree_started(&mut self, w: &Writer, phase: Phase, goal_distance: Option<u32>) {
        let path = EntityPath::from(self.paths.best_cost(phase));
        let r = scene::log_best_cost_style(&w.rec, &path, &self.strategy, &phase_name(phase));
        w.ok(r);
        w.scalar(&path, f64::NAN);
        if self.plan_cost.is_none() {
            w.scalar(&self.plan_cost_path, f64::NAN);
        }
        if let Some(d) = goal_distance {
            w.scalar(&self.goal_distance, d as f64);
        }
        self.best_cost = Some(path);
    }

    /// The end of an iteration: the tree size and the steps to the goal
    /// every iteration (the viewer's step interpolation showed values one
    /// change late when they were logged only on change); the time per
    /// iteration as the mean of every [`MS_WINDOW`] iterations (less noise,
    /// fewer rows); both costs every iteration once they exist (step lines,
    /// not lone points).
    pub fn iteration(&mut self, w: &Writer, ev: &IterationDone<'_>) {
        self.tree_size(w, ev.tree_size);
        if let Some(d) = ev.goal_distance {
            w.scalar(&self.goal_distance, d as f64);
        }
        self.ms.0 += ev.seconds * 1e3;
        self.ms.1 += 1;
        if self.ms.1 >= MS_WINDOW {
            self.log_ms(w);
        }
        if let (Some(c), Some(path)) = (ev.best_cost, &self.best_cost) {
            w.scalar(path, c);
        }
        self.log_plan_cost(w, ev.iteration);
    }

    /// An iteration that is not recorded: its time still counts in the
    /// mean milliseconds per iteration.
    pub fn skipped(&mut self, ev: &IterationDone<'_>) {
        self.ms.0 += ev.seconds * 1e3;
        self.ms.1 += 1;
    }

    /// Logs the mean milliseconds per iteration since the last time, if any
    /// (at a tree's end, so that the series reaches its last iteration).
    pub fn log_ms(&mut self, w: &Writer) {
        let (sum, n) = std::mem::take(&mut self.ms);
        if n > 0 {
            w.scalar(&self.iteration_ms, sum / n as f64);
        }
    }

    /// A better plan, found at `iteration`.
    pub fn plan_improved(&mut self, w: &Writer, cost: f64, iteration: u64) {
        self.plan_cost = Some((cost, u64::MAX));
        self.log_plan_cost(w, iteration);
    }

    /// Logs the best plan's cost at `iteration` (the current time), once per
    /// iteration, once there is a plan.
    pub fn log_plan_cost(&mut self, w: &Writer, iteration: u64) {
        let Some((cost, at)) = self.plan_cost else {
            return;
        };
        if at == iteration {
            return;
        }
        self.plan_cost = Some((cost, iteration));
        w.scalar(&self.plan_cost_path, cost);
    }

    /// Waits until everything logged so far is in the sink, then logs a
    /// checkpoint for `iteration`: the recorder calls this every
    /// [`FLUSH_SECONDS`](super::FLUSH_SECONDS) with the iteration up to which
    /// the growing tree's rows are sent, so a checkpoint for iteration `k` in
    /// a file means that the file holds everything up to iteration `k`: the
    /// place to look in an interrupted run's recording, whose last flush may
    /// be cut short (see [`super::RecordedRun::checkpoint`]).
    pub fn checkpoint(&mut self, w: &Writer, iteration: u64) {
        // What the writer holds goes out in any case.
        w.flush();
        if self.checkpoints_off {
            return;
        }
        // Bounded wait: a live viewer that does not keep up (or is not there)
        // delays one checkpoint, then checkpoints stop; the data still flows.
        if w.rec.flush_with_timeout(Duration::from_secs(2)).is_err() {
            self.checkpoints_off = true;
            return;
        }
        w.log_batches(
            &self.checkpoint_path,
            [SerializedComponentBatch::new(
                Arc::new(rerun::external::arrow::array::UInt64Array::from(vec![
                    iteration,
                ])),
                ComponentDescriptor::partial("iteration"),
            )],
        );
        w.flush();
    }
}
