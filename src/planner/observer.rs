//! The planner pushes events into an [`Observer`], as ripgrep's searcher pushes
//! matches into a `Sink`: one method per kind of event, each with a no-op
//! default, each taking a borrowed event. The Rerun recorder, the progress bar,
//! the benchmark's counters and the tests' probes are all observers; the
//! planner never knows which.

use std::ops::ControlFlow;

use crate::plan::Plan;
use crate::problem::Problem;
use crate::sampling::Sample;
use crate::tree::{Node, NodeId, Phase, Tree};

/// The start of one tree: the prefix tree, or the suffix tree of prefix goal `k`.
#[derive(Debug)]
pub struct TreeStarted<'a> {
    /// Which tree.
    pub phase: Phase,
    /// Global iteration counter when the tree starts.
    pub iteration: u64,
    /// The root node (id 0 of the tree).
    pub root: &'a Node,
    /// For a suffix tree: the automaton state the cycle must return to.
    pub cycle_state: Option<usize>,
    /// The tree: its root alone, or for a resumed tree every node so far.
    pub tree: &'a Tree,
    /// Whether an earlier tree is growing again (the prefix tree after every
    /// suffix failed), not a new one.
    pub resumed: bool,
    /// The tree's fewest waypoint steps to its goal now (see
    /// [`IterationDone::goal_distance`]).
    pub goal_distance: Option<u32>,
}

/// One sample drawn by the sampler.
#[derive(Debug)]
pub struct Sampled<'a> {
    /// Which tree is growing.
    pub phase: Phase,
    /// Global iteration counter (the recording's `iteration` timeline).
    pub iteration: u64,
    /// Iteration within this tree, from 1.
    pub tree_iteration: u64,
    /// The sample and the decision that produced it.
    pub sample: &'a Sample,
    /// The tree node nearest to `x_rand`, from which the tree is steered.
    pub nearest: NodeId,
    /// The growing tree as the sample was drawn (the decision names its nodes).
    pub tree: &'a Tree,
    /// The steered point, `None` when it fell outside the free space.
    pub x_new: Option<crate::workspace::Point>,
}

/// A node joined the tree.
#[derive(Debug)]
pub struct NodeAdded<'a> {
    /// Which tree.
    pub phase: Phase,
    /// Global iteration counter.
    pub iteration: u64,
    /// The new node's id in its tree.
    pub id: NodeId,
    /// The node itself (point, automaton state, label, parent, cost).
    pub node: &'a Node,
    /// The parent's point, for drawing the edge.
    pub parent_point: crate::workspace::Point,
}

/// A node changed parent because the new node offers a cheaper path.
#[derive(Debug)]
pub struct Rewired {
    /// Which tree.
    pub phase: Phase,
    /// Global iteration counter.
    pub iteration: u64,
    /// The node that moved.
    pub node: NodeId,
    /// Its previous parent.
    pub old_parent: NodeId,
    /// Its new parent (the node added this iteration).
    pub new_parent: NodeId,
    /// Its new cost; the whole subtree below it dropped by `old_cost - new_cost`.
    pub new_cost: f64,
    /// Its previous cost.
    pub old_cost: f64,
    /// Its point, and its old and new parents' (for drawing the change).
    pub points: [crate::workspace::Point; 3],
}

/// A goal node was found: an accepting prefix node, or a node closing a suffix cycle.
#[derive(Debug)]
pub struct GoalFound {
    /// Which tree.
    pub phase: Phase,
    /// Global iteration counter.
    pub iteration: u64,
    /// The goal node.
    pub node: NodeId,
    /// Cost of the prefix to it, or of the closed cycle.
    pub cost: f64,
    /// Whether it is the first goal of this tree.
    pub first: bool,
}

/// The end of an iteration, with running figures for time series and the
/// growing tree lent for inspection (tests check its invariants on it).
#[derive(Debug)]
pub struct IterationDone<'a> {
    /// Which tree.
    pub phase: Phase,
    /// The growing tree as it is now.
    pub tree: &'a Tree,
    /// Global iteration counter.
    pub iteration: u64,
    /// What came of the sample: nodes added, or why none was.
    pub outcome: Extension,
    /// The fewest waypoint steps from a node of the tree to its goal in the
    /// product of the automaton and the regions (`0` once a goal is in the
    /// tree, `None` while none can reach it): the tree's progress.
    pub goal_distance: Option<u32>,
    /// Nodes in the growing tree.
    pub tree_size: usize,
    /// Best goal cost of this tree so far.
    pub best_cost: Option<f64>,
    /// Wall-clock seconds spent in this iteration (not logical content: differs run to run).
    pub seconds: f64,
}

/// What an iteration made of its sample: the nodes it added, or which check
/// stopped it from adding any.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extension {
    /// Nodes added at `x_new` (one per automaton state reached), and how many
    /// near nodes were rewired through them.
    Added {
        /// Nodes added.
        nodes: usize,
        /// Near nodes that got a new, cheaper parent.
        rewired: usize,
    },
    /// `x_new` (the step from the nearest node toward `x_rand`) is inside an
    /// obstacle or outside the workspace.
    NotFree,
    /// `x_new` is a point the tree already has: nothing new.
    Duplicate,
    /// No near node (the nearest included) may move to `x_new`: every segment
    /// crosses an obstacle or changes the label more than once.
    NoValidSegment {
        /// Near nodes tried (the nearest included).
        near: usize,
        /// What is wrong with the nearest node's segment.
        nearest: Option<crate::workspace::SegmentFault>,
    },
    /// Some segments are valid, but the automaton has no transition from
    /// those nodes' states on their labels.
    NoTransition {
        /// Near nodes with a valid segment.
        valid: usize,
    },
}

/// The end of one tree.
#[derive(Debug)]
pub struct TreeFinished<'a> {
    /// Which tree.
    pub phase: Phase,
    /// Global iteration counter.
    pub iteration: u64,
    /// Iterations this tree ran.
    pub iterations: u64,
    /// Final size.
    pub nodes: usize,
    /// Goal nodes found.
    pub goals: usize,
    /// The tree as it ended.
    pub tree: &'a Tree,
}

/// What the NN strategy predicted for a tree root (once per tree, before its
/// first iteration): the hook for PathNet and StateNet (the Rerun recorder
/// draws the heatmap and the probabilities).
#[derive(Clone, Copy, Debug)]
pub struct NnPredictions<'a> {
    /// Which tree is growing.
    pub phase: Phase,
    /// Global iteration counter.
    pub iteration: u64,
    /// PathNet's heatmap, row-major, `width * height` values in `[0, 1]`; row 0
    /// is the top of the workspace (largest y), column 0 its left (smallest x).
    pub heatmap: &'a [f32],
    /// Heatmap width in cells.
    pub width: usize,
    /// Heatmap height in cells.
    pub height: usize,
    /// StateNet's probability of each automaton state, by state id.
    pub state_probabilities: &'a [f32],
}

/// Why an observer stopped a run (see [`Observer::iteration_done`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stop {
    /// In words, for the user: "time cap of 600 s reached".
    pub reason: String,
}

/// Receives the planner's events. Every method defaults to doing nothing.
pub trait Observer {
    /// Once, before planning: the problem (workspace, automaton, parameters).
    fn problem(&mut self, _problem: &Problem) {}
    /// A tree starts growing.
    fn tree_started(&mut self, _ev: &TreeStarted<'_>) {}
    /// A sample was drawn and steered.
    fn sampled(&mut self, _ev: &Sampled<'_>) {}
    /// A node was added.
    fn node_added(&mut self, _ev: &NodeAdded<'_>) {}
    /// A node was rewired.
    fn rewired(&mut self, _ev: &Rewired) {}
    /// A goal was found.
    fn goal_found(&mut self, _ev: &GoalFound) {}
    /// An iteration ended. Returning [`ControlFlow::Break`] stops the run: the
    /// planner ends it with [`PlanError::Stopped`](super::PlanError::Stopped),
    /// carrying the reason (a time cap, a user's interrupt).
    fn iteration_done(&mut self, _ev: &IterationDone) -> ControlFlow<Stop> {
        ControlFlow::Continue(())
    }
    /// A tree stopped growing.
    fn tree_finished(&mut self, _ev: &TreeFinished<'_>) {}
    /// The best complete plan improved (also called for the first plan).
    fn plan_improved(&mut self, _iteration: u64, _plan: &Plan) {}
    /// Planning ended, with the final plan when there is one.
    fn finished(&mut self, _iteration: u64, _plan: Option<&Plan>) {}
    /// The NN-guided sampler's predictions (PathNet heatmap, StateNet probabilities).
    fn nn_predictions(&mut self, _ev: &NnPredictions<'_>) {}
}

/// The observer that ignores everything (benchmarks).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoopObserver;

impl Observer for NoopObserver {}

impl<O: Observer + ?Sized> Observer for &mut O {
    fn problem(&mut self, p: &Problem) {
        (**self).problem(p)
    }
    fn tree_started(&mut self, ev: &TreeStarted<'_>) {
        (**self).tree_started(ev)
    }
    fn sampled(&mut self, ev: &Sampled<'_>) {
        (**self).sampled(ev)
    }
    fn node_added(&mut self, ev: &NodeAdded<'_>) {
        (**self).node_added(ev)
    }
    fn rewired(&mut self, ev: &Rewired) {
        (**self).rewired(ev)
    }
    fn goal_found(&mut self, ev: &GoalFound) {
        (**self).goal_found(ev)
    }
    fn iteration_done(&mut self, ev: &IterationDone) -> ControlFlow<Stop> {
        (**self).iteration_done(ev)
    }
    fn tree_finished(&mut self, ev: &TreeFinished<'_>) {
        (**self).tree_finished(ev)
    }
    fn plan_improved(&mut self, it: u64, plan: &Plan) {
        (**self).plan_improved(it, plan)
    }
    fn finished(&mut self, it: u64, plan: Option<&Plan>) {
        (**self).finished(it, plan)
    }
    fn nn_predictions(&mut self, ev: &NnPredictions<'_>) {
        (**self).nn_predictions(ev)
    }
}

/// Two observers fed the same events, `.0` first.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn problem(&mut self, p: &Problem) {
        self.0.problem(p);
        self.1.problem(p);
    }
    fn tree_started(&mut self, ev: &TreeStarted<'_>) {
        self.0.tree_started(ev);
        self.1.tree_started(ev);
    }
    fn sampled(&mut self, ev: &Sampled<'_>) {
        self.0.sampled(ev);
        self.1.sampled(ev);
    }
    fn node_added(&mut self, ev: &NodeAdded<'_>) {
        self.0.node_added(ev);
        self.1.node_added(ev);
    }
    fn rewired(&mut self, ev: &Rewired) {
        self.0.rewired(ev);
        self.1.rewired(ev);
    }
    fn goal_found(&mut self, ev: &GoalFound) {
        self.0.goal_found(ev);
        self.1.goal_found(ev);
    }
    fn iteration_done(&mut self, ev: &IterationDone) -> ControlFlow<Stop> {
        // Both see the event; the first to stop gives the reason.
        let a = self.0.iteration_done(ev);
        let b = self.1.iteration_done(ev);
        match (a, b) {
            (ControlFlow::Break(s), _) | (_, ControlFlow::Break(s)) => ControlFlow::Break(s),
            _ => ControlFlow::Continue(()),
        }
    }
    fn tree_finished(&mut self, ev: &TreeFinished<'_>) {
        self.0.tree_finished(ev);
        self.1.tree_finished(ev);
    }
    fn plan_improved(&mut self, it: u64, plan: &Plan) {
        self.0.plan_improved(it, plan);
        self.1.plan_improved(it, plan);
    }
    fn finished(&mut self, it: u64, plan: Option<&Plan>) {
        self.0.finished(it, plan);
        self.1.finished(it, plan);
    }
    fn nn_predictions(&mut self, ev: &NnPredictions<'_>) {
        self.0.nn_predictions(ev);
        self.1.nn_predictions(ev);
    }
}

/// An observer that may be absent (e.g. a recorder only when `--record` is given).
impl<O: Observer> Observer for Option<O> {
    fn problem(&mut self, p: &Problem) {
        if let Some(o) = self {
            o.problem(p)
        }
    }
    fn tree_started(&mut self, ev: &TreeStarted<'_>) {
        if let Some(o) = self {
            o.tree_started(ev)
        }
    }
    fn sampled(&mut self, ev: &Sampled<'_>) {
        if let Some(o) = self {
            o.sampled(ev)
        }
    }
    fn node_added(&mut self, ev: &NodeAdded<'_>) {
        if let Some(o) = self {
            o.node_added(ev)
        }
    }
    fn rewired(&mut self, ev: &Rewired) {
        if let Some(o) = self {
            o.rewired(ev)
        }
    }
    fn goal_found(&mut self, ev: &GoalFound) {
        if let Some(o) = self {
            o.goal_found(ev)
        }
    }
    fn iteration_done(&mut self, ev: &IterationDone) -> ControlFlow<Stop> {
        match self {
            Some(o) => o.iteration_done(ev),
            None => ControlFlow::Continue(()),
        }
    }
    fn tree_finished(&mut self, ev: &TreeFinished<'_>) {
        if let Some(o) = self {
            o.tree_finished(ev)
        }
    }
    fn plan_improved(&mut self, it: u64, plan: &Plan) {
        if let Some(o) = self {
            o.plan_improved(it, plan)
        }
    }
    fn finished(&mut self, it: u64, plan: Option<&Plan>) {
        if let Some(o) = self {
            o.finished(it, plan)
        }
    }
    fn nn_predictions(&mut self, ev: &NnPredictions<'_>) {
        if let Some(o) = self {
            o.nn_predictions(ev)
        }
    }
}
