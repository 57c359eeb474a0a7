//! The planner pushes events into an [`Observer`], as ripgrep's searcher pushes
//! matches into a `Sink`: one method per kind of event, each with a no-op
//! default, each taking a borrowed event, each able to stop the run. The Rerun recorder, the progress bar,
//! the benchmark's counters and the tests' probes are all observers; the
//! planner never knows which.

use std::ops::ControlFlow;

use thiserror::Error;

use crate::plan::{Plan, StopReason};
use crate::problem::Problem;
use crate::sampling::{Decision, Guidance};
use crate::tree::{Node, NodeId, Phase, Tree};
use crate::workspace::Point;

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
#[derive(Debug, Clone, Copy)]
pub struct Sampled<'a> {
    /// Which tree is growing.
    pub phase: Phase,
    /// Global iteration counter (the recording's `iteration` timeline).
    pub iteration: u64,
    /// Iteration within this tree, from 1.
    pub tree_iteration: u64,
    /// `x_rand`.
    pub x_rand: Point,
    /// Why it was drawn: the sampler's record of the draw, lent.
    pub decision: &'a dyn Decision,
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
#[derive(Clone, Debug)]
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
#[derive(Clone, Debug)]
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

/// What a strategy prepared for a tree (once per tree root, before its
/// first iteration; again when the prefix tree resumes): its [`Guidance`],
/// e.g. the NN-guided strategy's heatmap and state probabilities.
#[derive(Clone, Copy, Debug)]
pub struct GuidanceReady<'a> {
    /// Which tree is growing.
    pub phase: Phase,
    /// Global iteration counter.
    pub iteration: u64,
    /// What the strategy prepared.
    pub guidance: &'a Guidance,
}

/// A debugger (`nngtl debug`) paused the run here and waits for a command:
/// what an observer batched should reach its sinks now (a live viewer then
/// shows everything up to this point), and `reason` says why it stopped.
/// Not a planner event: the planner never sends it, and a run nobody
/// pauses sees none.
#[derive(Clone, Copy, Debug)]
pub struct Paused<'a> {
    /// Global iteration counter where the run stands (or, for a point
    /// replayed from the seed, stood).
    pub iteration: u64,
    /// Why it stopped, in words ("paused at 50: sample in l2").
    pub reason: &'a str,
}

/// An observer failed and the run cannot go on as asked (e.g. a recording
/// that cannot be written).
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error("{observer}: {message}")]
pub struct ObserverError {
    /// Which observer, in words ("recording").
    pub observer: &'static str,
    /// What went wrong.
    pub message: String,
}

/// Why an observer stopped a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Stop {
    /// Asked to stop, in words for the user ("interrupted").
    Requested {
        /// The reason.
        reason: String,
    },
    /// The observer failed: the run ends at once with this error.
    Failed(ObserverError),
}

/// What every event returns: go on, or stop the run ([`Stop`]).
pub type Flow = ControlFlow<Stop>;

/// Go on.
pub const CONTINUE: Flow = ControlFlow::Continue(());

/// Receives the planner's events. Every method defaults to doing nothing;
/// every one may stop the run by returning [`ControlFlow::Break`]: the
/// planner ends the run at once with
/// [`PlanError::Stopped`](super::PlanError::Stopped) or
/// [`PlanError::Observer`](super::PlanError::Observer), after telling the
/// observer [`Observer::tree_finished`] and [`Observer::finished`].
pub trait Observer {
    /// Once, before planning: the problem (workspace, automaton, parameters).
    fn problem(&mut self, _problem: &Problem) -> Flow {
        CONTINUE
    }
    /// A tree starts growing.
    fn tree_started(&mut self, _ev: &TreeStarted<'_>) -> Flow {
        CONTINUE
    }
    /// The strategy's guidance for the tree that starts.
    fn guidance(&mut self, _ev: &GuidanceReady<'_>) -> Flow {
        CONTINUE
    }
    /// A sample was drawn and steered.
    fn sampled(&mut self, _ev: &Sampled<'_>) -> Flow {
        CONTINUE
    }
    /// A node was added.
    fn node_added(&mut self, _ev: &NodeAdded<'_>) -> Flow {
        CONTINUE
    }
    /// A node was rewired.
    fn rewired(&mut self, _ev: &Rewired) -> Flow {
        CONTINUE
    }
    /// A goal was found.
    fn goal_found(&mut self, _ev: &GoalFound) -> Flow {
        CONTINUE
    }
    /// An iteration ended.
    fn iteration_done(&mut self, _ev: &IterationDone) -> Flow {
        CONTINUE
    }
    /// A tree stopped growing.
    fn tree_finished(&mut self, _ev: &TreeFinished<'_>) -> Flow {
        CONTINUE
    }
    /// The best complete plan improved (also called for the first plan).
    fn plan_improved(&mut self, _iteration: u64, _plan: &Plan) -> Flow {
        CONTINUE
    }
    /// The run stopped before the planner was done with it (a budget used
    /// up, a cap, a stop asked for), just before [`Observer::finished`].
    fn stopped(&mut self, _iteration: u64, _reason: &StopReason) -> Flow {
        CONTINUE
    }
    /// Planning ended, with the final plan when there is one. (A stop it
    /// returns is an error of the observer's own: a recording that could not
    /// be finished.)
    fn finished(&mut self, _iteration: u64, _plan: Option<&Plan>) -> Flow {
        CONTINUE
    }
    /// A debugger paused the run (see [`Paused`]): send what is batched.
    /// Default: nothing to send.
    fn paused(&mut self, _ev: &Paused<'_>) -> Flow {
        CONTINUE
    }
    /// Whether the observer reads the samplers' decisions (the default):
    /// when it does not, a sampler may leave out what its draw did not
    /// need (the biased waypoint of a draw that was not aimed), which
    /// changes no draw.
    fn reads_decisions(&self) -> bool {
        true
    }
}

/// The observer that ignores everything (a run nobody watches: `reproduce`,
/// the optimum's checks; benchmarks use it under a time cap).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoopObserver;

impl Observer for NoopObserver {
    fn reads_decisions(&self) -> bool {
        false
    }
}

/// Forwards every event (one line per method).
macro_rules! forward {
    ($($method:ident($($arg:ident: $ty:ty),*);)+) => {
        impl<O: Observer + ?Sized> Observer for &mut O {
            fn reads_decisions(&self) -> bool {
                (**self).reads_decisions()
            }
            $(#[inline]
            fn $method(&mut self, $($arg: $ty),*) -> Flow {
                (**self).$method($($arg),*)
            })+
        }

        /// Two observers fed the same events, `.0` first; both see every
        /// event, and the first to stop gives the reason.
        impl<A: Observer, B: Observer> Observer for (A, B) {
            fn reads_decisions(&self) -> bool {
                self.0.reads_decisions() || self.1.reads_decisions()
            }
            $(#[inline]
            fn $method(&mut self, $($arg: $ty),*) -> Flow {
                let a = self.0.$method($($arg),*);
                let b = self.1.$method($($arg),*);
                if a.is_break() { a } else { b }
            })+
        }

        /// An observer that may be absent (e.g. a recorder only when `--record` is given).
        impl<O: Observer> Observer for Option<O> {
            fn reads_decisions(&self) -> bool {
                self.as_ref().is_some_and(|o| o.reads_decisions())
            }
            $(#[inline]
            fn $method(&mut self, $($arg: $ty),*) -> Flow {
                match self {
                    Some(o) => o.$method($($arg),*),
                    None => CONTINUE,
                }
            })+
        }
    };
}

forward! {
    problem(p: &Problem);
    tree_started(ev: &TreeStarted<'_>);
    guidance(ev: &GuidanceReady<'_>);
    sampled(ev: &Sampled<'_>);
    node_added(ev: &NodeAdded<'_>);
    rewired(ev: &Rewired);
    goal_found(ev: &GoalFound);
    iteration_done(ev: &IterationDone);
    tree_finished(ev: &TreeFinished<'_>);
    plan_improved(it: u64, plan: &Plan);
    stopped(it: u64, reason: &StopReason);
    finished(it: u64, plan: Option<&Plan>);
    paused(ev: &Paused<'_>);
}
