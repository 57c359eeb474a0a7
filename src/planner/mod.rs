//! TL-RRT* (Luo, Kantaros, Zavlanos 2021) over workspace x automaton: a prefix
//! tree from `(x0, q0)` to an accepting state, then a suffix tree from that goal
//! back to it. One planner, any [`Sampler`]; events go to an [`Observer`].
//!
//! Steering: every strategy steers `x_new` from the nearest tree node toward
//! `x_rand` by at most the step size (the paper's TL-RRT* description), so that
//! strategies are compared on the same tree growth rule.

//!
//! Lifecycle: [`Planner::new`] takes the problem, the sampler, the observer,
//! the seed and the [`Termination`]; [`Planner::run`] starts from scratch
//! every time (counters reset, generator re-seeded), so a second call plans
//! the same again.
//!
//! May import: `buchi`, `workspace`, `problem`, `tree`, `plan`, `check` and
//! `sampling`; never `nn` (a strategy's guidance reaches the observer as
//! [`crate::sampling::Guidance`]), `recording` or `bench` (they are
//! observers).

mod background;
mod extend;
use extend::Scratch;
pub mod observer;
mod termination;

pub use background::Background;
pub use observer::{Flow, NoopObserver, Observer, ObserverError, Stop};
pub use termination::{Budget, Progress, StopReason, Termination};

use std::ops::ControlFlow;
use std::time::Instant;

use rand::SeedableRng;
use thiserror::Error;

use crate::buchi::{Letter, PlanningAutomaton, StateId, UNREACHABLE};
use crate::plan::{Plan, PlanStats, TreeStats};
use crate::problem::{Problem, ProblemError};
use crate::sampling::{PlannerRng, SampleContext, Sampler};
use crate::tree::{Node, NodeId, Phase, Tree};
use crate::workspace::Point;
use observer::{Extension, GoalFound, IterationDone, Sampled, TreeFinished, TreeStarted};
use observer::{GuidanceReady, ObserverError as ObsError};

/// Why planning failed.
#[derive(Debug, Error)]
pub enum PlanError {
    /// The scenario and automaton do not make a planning problem, or the
    /// task is unsatisfiable from the start.
    #[error(transparent)]
    Problem(#[from] ProblemError),
    /// The prefix tree used up its budget.
    #[error("no feasible prefix within {iterations} iterations ({nodes} nodes)")]
    PrefixBudget {
        /// Iterations run.
        iterations: u64,
        /// Tree size.
        nodes: usize,
    },
    /// The sampler could not prepare a tree (e.g. a network failed to run).
    #[error("the {strategy} sampler failed: {message}")]
    Sampler {
        /// The strategy.
        strategy: &'static str,
        /// What went wrong.
        message: String,
    },
    /// A termination condition (a time cap, a cap on the whole run) or an
    /// observer (an interrupt) stopped the run.
    #[error("stopped in the {phase} tree at iteration {iteration}: {reason}")]
    Stopped {
        /// The tree growing then.
        phase: Phase,
        /// Global iteration counter then.
        iteration: u64,
        /// The reason.
        reason: StopReason,
    },
    /// An observer failed (a recording that cannot be written): the run
    /// ended at once.
    #[error("stopped in the {phase} tree at iteration {iteration}: {source}")]
    Observer {
        /// The tree growing then.
        phase: Phase,
        /// Global iteration counter then.
        iteration: u64,
        /// What failed.
        source: ObsError,
    },
    /// No suffix tree closed a cycle within its budget.
    #[error(
        "found {goals} prefix goal(s) but no suffix cycle back to any of them within {iterations} iterations each"
    )]
    SuffixBudget {
        /// Prefix goals tried.
        goals: usize,
        /// Iterations per suffix tree.
        iterations: u64,
    },
}

impl PlanError {
    /// Why the run stopped, when it stopped on a budget, a cap or a stop
    /// asked for (not on bad input or a failure).
    pub fn stop_reason(&self) -> Option<StopReason> {
        match self {
            PlanError::PrefixBudget { iterations, .. }
            | PlanError::SuffixBudget { iterations, .. } => Some(StopReason::IterationBudget {
                iterations: *iterations,
            }),
            PlanError::Stopped { reason, .. } => Some(reason.clone()),
            _ => None,
        }
    }
}

/// Result of a successful run.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The best plan found.
    pub plan: Plan,
    /// Iterations, nodes and time.
    pub stats: PlanStats,
}

/// What one suffix tree gave.
enum SuffixTry {
    /// The termination stopped it without a goal, and a plan exists: the run ends.
    Capped,
    /// No cycle: the next prefix goal is tried.
    NoCycle,
    /// A cycle: the plan's total cost, the plan, the suffix tree's figures.
    Found(f64, Plan, TreeStats),
}

struct TreeRun {
    tree: Tree,
    phase: Phase,
    /// Suffix: the state and point the cycle returns to.
    cycle: Option<(StateId, Point)>,
    goals: Vec<NodeId>,
    /// Per node: for a goal, what its goal cost adds to its node cost (the
    /// closing segment of a suffix cycle; 0 for a prefix goal).
    goal_extra: Vec<Option<f64>>,
    /// The cheapest goal, kept as a running minimum: goal costs only drop
    /// (rewiring), so the minimum is updated where a goal is found or a
    /// rewiring reaches one, and an iteration costs the same however many
    /// goals there are.
    best: Option<(NodeId, f64)>,
    iterations: u64,
    first: Option<TreeStats>,
    /// A suffix whose root loops on its own label needs no tree.
    trivial: bool,
    /// When the tree started (its clock: `TreeStats::seconds`).
    started: Instant,
    /// The fewest waypoint steps from a node to the goal so far, over the
    /// first `scanned` nodes (see [`TreeRun::goal_distance`]).
    distance: u32,
    scanned: usize,
}

impl TreeRun {
    /// The fewest waypoint steps from any node of the tree to its goal in the
    /// product graph: a prefix goal for the prefix tree, the cycle's return
    /// for a suffix tree (`None` while no node can reach it). What S-2's
    /// `D_min` is for the biased strategy, computed for every strategy;
    /// O(new nodes) per call.
    fn goal_distance(&mut self, problem: &Problem) -> Option<u32> {
        let nl = problem.num_letters();
        let back = self
            .cycle
            .and_then(|(q, _)| problem.return_distances(q, self.tree.node(0).letter));
        for n in &self.tree.nodes()[self.scanned..] {
            let i = n.state * nl + n.letter;
            let d = match (self.cycle, back) {
                (Some(_), Some(t)) => t[i],
                (Some(_), None) => UNREACHABLE,
                (None, _) => problem
                    .goal_states()
                    .iter()
                    .filter_map(|&f| problem.approach_distances(f))
                    .map(|t| t[i])
                    .min()
                    .unwrap_or(UNREACHABLE),
            };
            self.distance = self.distance.min(d);
        }
        self.scanned = self.tree.len();
        (self.distance != UNREACHABLE).then_some(self.distance)
    }

    /// Cost of goal `g`: its prefix cost, or the closed cycle's.
    fn goal_cost(&self, g: NodeId) -> f64 {
        let n = self.tree.node(g);
        match self.cycle {
            Some((_, root)) => n.cost + (n.point - root).norm(),
            None => n.cost,
        }
    }

    /// The cheapest goal and its cost (ties: the lower id).
    fn best_goal(&self) -> Option<(NodeId, f64)> {
        self.best
    }

    /// Offers goal `g` at cost `c` to the running minimum.
    fn offer(&mut self, g: NodeId, c: f64) {
        if self
            .best
            .is_none_or(|(b, bc)| c.total_cmp(&bc).then(g.cmp(&b)).is_lt())
        {
            self.best = Some((g, c));
        }
    }

    /// Marks `g` a goal and offers it.
    fn add_goal(&mut self, g: NodeId) {
        self.goals.push(g);
        let n = self.tree.node(g);
        let extra = match self.cycle {
            Some((_, root)) => (n.point - root).norm(),
            None => 0.0,
        };
        if self.goal_extra.len() <= g {
            self.goal_extra.resize(g + 1, None);
        }
        self.goal_extra[g] = Some(extra);
        self.offer(g, n.cost + extra);
    }

    /// [`Tree::rewire`], keeping the running minimum.
    fn rewire(&mut self, id: NodeId, new_parent: NodeId, new_cost: f64) {
        if self.goals.is_empty() {
            self.tree.rewire(id, new_parent, new_cost);
            return;
        }
        let extra = &self.goal_extra;
        let mut best = self.best;
        self.tree.rewire_visit(id, new_parent, new_cost, |n, c| {
            if let Some(Some(e)) = extra.get(n) {
                let c = c + e;
                if best.is_none_or(|(b, bc)| c.total_cmp(&bc).then(n.cmp(&b)).is_lt()) {
                    best = Some((n, c));
                }
            }
        });
        self.best = best;
    }
}

/// The TL-RRT* planner.
pub struct Planner<'p, S: Sampler, O: Observer> {
    problem: &'p Problem,
    sampler: S,
    observer: O,
    seed: u64,
    rng: PlannerRng,
    termination: Termination,
    /// The iteration budgets (`termination.budget`).
    budget: Budget,
    iteration: u64,
    scratch: Scratch,
    /// Per state and letter (`q * letters + l`): the states it moves to, as
    /// [`mask_bit`]s, to pass over near nodes that cannot be parents.
    succ_mask: Vec<u64>,
    inference_seconds: f64,
    /// Iterations run past a tree's first goal (`--refine`), over all trees.
    refine_iterations: u64,
    /// When the run started (the termination's clock).
    run_started: Instant,
    /// The first stop an observer or the termination asked for; the run
    /// ends once the iteration it came in is complete.
    halt: Option<Stop>,
    /// Why the termination (not an observer) stopped the run, if it did.
    capped: Option<StopReason>,
    /// Why the sampler could not draw ([`Sampler::failure`]), if it could not.
    failure: Option<String>,
}

/// Keeps the first stop of `flow` in `halt`.
#[inline(always)]
fn note(halt: &mut Option<Stop>, flow: Flow) {
    if let ControlFlow::Break(stop) = flow
        && halt.is_none()
    {
        *halt = Some(stop);
    }
}

impl<'p, S: Sampler, O: Observer> Planner<'p, S, O> {
    /// A planner for `problem` drawing from `sampler`, reporting to `observer`,
    /// with every random choice from a generator seeded by `seed`, until
    /// `termination` (a [`Budget`] alone, or a [`Termination`] with more
    /// conditions).
    pub fn new(
        problem: &'p Problem,
        sampler: S,
        observer: O,
        seed: u64,
        termination: impl Into<Termination>,
    ) -> Self {
        let termination = termination.into();
        let aut = &problem.automaton;
        let succ_mask = (0..aut.num_states())
            .flat_map(|q| {
                (0..aut.num_letters())
                    .map(move |l| aut.successors(q, l).iter().fold(0, |m, &t| m | mask_bit(t)))
            })
            .collect();
        Planner {
            problem,
            sampler,
            observer,
            seed,
            rng: PlannerRng::seed_from_u64(seed),
            budget: termination.budget,
            termination,
            iteration: 0,
            scratch: Scratch::default(),
            succ_mask,
            inference_seconds: 0.0,
            refine_iterations: 0,
            run_started: Instant::now(),
            halt: None,
            capped: None,
            failure: None,
        }
    }

    /// Back to the state [`Planner::new`] left: counters zero, the
    /// generator re-seeded (the sampler keeps only caches that depend on
    /// the problem and the tree root). [`Planner::run`] calls it first.
    pub fn clear(&mut self) {
        self.rng = PlannerRng::seed_from_u64(self.seed);
        self.iteration = 0;
        self.inference_seconds = 0.0;
        self.refine_iterations = 0;
        self.run_started = Instant::now();
        self.halt = None;
        self.capped = None;
        self.failure = None;
    }

    /// The observer, e.g. to finish a recording.
    pub fn observer_mut(&mut self) -> &mut O {
        &mut self.observer
    }

    /// The sampler, e.g. to ask which guide it used ([`Sampler::guide`]).
    pub fn sampler(&self) -> &S {
        &self.sampler
    }

    /// Gives the observer back.
    pub fn into_observer(self) -> O {
        self.observer
    }

    /// Plans: the prefix tree until its first goal (plus `refine` iterations),
    /// then suffix trees for the cheapest prefix goals; returns the plan
    /// minimising `lambda * J_pre + (1 - lambda) * J_suf`. Starts from
    /// scratch ([`Planner::clear`]): the same planner plans the same again.
    pub fn run(&mut self) -> Result<Outcome, PlanError> {
        self.clear();
        let problem = self.problem;
        let flow = self.observer.problem(problem);
        note(&mut self.halt, flow);
        let result = match self.halt.take() {
            Some(stop) => Err(self.stop_error(Phase::Prefix, stop)),
            None => self.run_inner(),
        };
        let stopped = match &result {
            Ok(o) => o.stats.stopped.clone(),
            Err(e) => e.stop_reason(),
        };
        if let Some(reason) = &stopped {
            // A stop asked now changes nothing: the run has ended.
            let _ = self.observer.stopped(self.iteration, reason);
        }
        let flow = self
            .observer
            .finished(self.iteration, result.as_ref().ok().map(|o| &o.plan));
        match (result, flow) {
            (Ok(_), ControlFlow::Break(stop)) => Err(self.stop_error(Phase::Prefix, stop)),
            (result, _) => result,
        }
    }

    /// The error a stop ends the run with.
    fn stop_error(&self, phase: Phase, stop: Stop) -> PlanError {
        if let Some(message) = &self.failure {
            return PlanError::Sampler {
                strategy: self.sampler.name(),
                message: format!("at iteration {}: {message}", self.iteration),
            };
        }
        match stop {
            Stop::Requested { reason } => PlanError::Stopped {
                phase,
                iteration: self.iteration,
                reason: self
                    .capped
                    .clone()
                    .unwrap_or(StopReason::Observer { reason }),
            },
            Stop::Failed(source) => PlanError::Observer {
                phase,
                iteration: self.iteration,
                source,
            },
        }
    }

    fn run_inner(&mut self) -> Result<Outcome, PlanError> {
        let problem = self.problem;
        problem.check_feasible()?;
        let x0 = problem.workspace.start;
        let root = Node {
            point: x0,
            state: problem.automaton.initial(),
            letter: problem.letter_at(&x0),
            parent: None,
            cost: 0.0,
        };
        let mut prefix = self.grow(Phase::Prefix, root, None)?;
        let prefix_inference_seconds = self.inference_seconds;
        let Some(prefix_first) = prefix.first.clone() else {
            return Err(PlanError::PrefixBudget {
                iterations: prefix.iterations,
                nodes: prefix.tree.len(),
            });
        };
        let (plan, suffix_first) = self.suffixes(&mut prefix)?;
        Ok(Outcome {
            plan,
            stats: PlanStats {
                prefix: prefix_first,
                suffix: suffix_first,
                total_iterations: self.iteration,
                inference_seconds: self.inference_seconds,
                prefix_inference_seconds,
                refine_iterations: self.refine_iterations,
                stopped: self.capped.clone(),
            },
        })
    }

    /// The suffix trees of the prefix goals and the cheapest plan through
    /// them. Every prefix goal is a candidate, cheapest first by `lambda *
    /// pre` plus a lower bound of the suffix's share; at most
    /// `max_suffix_trees` suffix trees (the `[planner]` key; 0: no limit).
    /// When every suffix fails, the prefix tree resumes for another goal.
    fn suffixes(&mut self, prefix: &mut TreeRun) -> Result<(Plan, TreeStats), PlanError> {
        let limit = match self.budget.max_suffix_trees {
            0 => usize::MAX,
            n => n,
        };
        let mut tried: Vec<NodeId> = Vec::new();
        let mut best: Option<(f64, Plan, TreeStats)> = None;
        loop {
            for (g, pre_cost, key) in self.suffix_candidates(prefix, &tried) {
                if tried.len() >= limit
                    || best.as_ref().is_some_and(|(t, _, _)| key >= *t)
                    || (self.budget.refine == 0 && best.is_some())
                {
                    break;
                }
                let k = tried.len();
                tried.push(g);
                let (total, plan, first) =
                    match self.suffix_through(prefix, k, g, pre_cost, best.is_some())? {
                        SuffixTry::Capped => break,
                        SuffixTry::NoCycle => continue,
                        SuffixTry::Found(total, plan, first) => (total, plan, first),
                    };
                if best.as_ref().is_none_or(|(t, _, _)| total < *t) {
                    let flow = self.observer.plan_improved(self.iteration, &plan);
                    note(&mut self.halt, flow);
                    best = Some((total, plan, first));
                    if let Some(stop) = self.halt.take() {
                        return Err(self.stop_error(Phase::Suffix(k), stop));
                    }
                }
                if self.capped.is_some() {
                    break;
                }
            }
            if best.is_some()
                || tried.len() >= limit
                || prefix.iterations >= self.budget.max_iterations
            {
                break;
            }
            // Every suffix failed for the goals found so far: look for another.
            let before = prefix.goals.len();
            self.resume(prefix)?;
            if prefix.goals.len() == before {
                break;
            }
        }
        match best {
            Some((_, plan, suffix_first)) => Ok((plan, suffix_first)),
            None => Err(PlanError::SuffixBudget {
                goals: tried.len(),
                iterations: self.budget.max_iterations,
            }),
        }
    }

    /// The prefix goals not yet `tried`, with their prefix cost and their
    /// key (`lambda * pre + (1 - lambda) * lower bound of the suffix`),
    /// cheapest key first (ties: the lower id).
    fn suffix_candidates(&self, prefix: &TreeRun, tried: &[NodeId]) -> Vec<(NodeId, f64, f64)> {
        let lambda = self.problem.config.lambda;
        let mut candidates: Vec<(NodeId, f64, f64)> = prefix
            .goals
            .iter()
            .filter(|g| !tried.contains(g))
            .map(|&g| {
                let pre = prefix.goal_cost(g);
                let lb = self.suffix_lower_bound(prefix.tree.node(g));
                (g, pre, lambda * pre + (1.0 - lambda) * lb)
            })
            .collect();
        candidates.sort_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)));
        candidates
    }

    /// Grows the `k`-th suffix tree, from prefix goal `g` (prefix cost
    /// `pre_cost`), and the plan through its cheapest cycle. A suffix tree
    /// the termination stopped comes back when it has a goal; without one
    /// the run ends with the plan found before (`have_best`), if any (an
    /// observer's stop is always an error).
    fn suffix_through(
        &mut self,
        prefix: &TreeRun,
        k: usize,
        g: NodeId,
        pre_cost: f64,
        have_best: bool,
    ) -> Result<SuffixTry, PlanError> {
        let lambda = self.problem.config.lambda;
        let gnode = prefix.tree.node(g).clone();
        let root = Node {
            parent: None,
            cost: 0.0,
            ..gnode.clone()
        };
        let suffix = match self.grow(Phase::Suffix(k), root, Some((gnode.state, gnode.point))) {
            Ok(suffix) => suffix,
            Err(_) if self.capped.is_some() && have_best => return Ok(SuffixTry::Capped),
            Err(e) => return Err(e),
        };
        let Some(first) = suffix.first.clone() else {
            return Ok(SuffixTry::NoCycle);
        };
        let (suffix_points, suffix_states, suf_cost) = if suffix.trivial {
            (vec![gnode.point], vec![gnode.state], 0.0)
        } else {
            let Some((sg, c)) = suffix.best_goal() else {
                return Ok(SuffixTry::NoCycle);
            };
            let path = suffix.tree.path_to(sg);
            let mut pts: Vec<Point> = path.iter().map(|&i| suffix.tree.node(i).point).collect();
            let mut sts: Vec<StateId> = path.iter().map(|&i| suffix.tree.node(i).state).collect();
            pts.push(gnode.point);
            sts.push(gnode.state);
            (pts, sts, c)
        };
        let total = lambda * pre_cost + (1.0 - lambda) * suf_cost;
        let path = prefix.tree.path_to(g);
        let plan = Plan {
            prefix: path.iter().map(|&i| prefix.tree.node(i).point).collect(),
            prefix_states: path.iter().map(|&i| prefix.tree.node(i).state).collect(),
            suffix: suffix_points,
            suffix_states,
            prefix_cost: pre_cost,
            suffix_cost: suf_cost,
            lambda,
            total,
        };
        Ok(SuffixTry::Found(total, plan, first))
    }

    /// Grows one tree until its first goal plus `refine` iterations, or its budget.
    fn grow(
        &mut self,
        phase: Phase,
        root: Node,
        cycle: Option<(StateId, Point)>,
    ) -> Result<TreeRun, PlanError> {
        let problem = self.problem;
        let ws = &problem.workspace;
        let tree = Tree::new(root, ws.min, ws.max);
        // Models run once per tree root, outside the tree's clock (their time
        // is reported apart, as `inference_seconds`).
        let ctx = SampleContext {
            problem,
            tree: &tree,
            phase,
            cycle,
            explain: self.observer.reads_decisions(),
        };
        let strategy = self.sampler.name();
        let done_at_root = self.done_at_root(tree.node(0), cycle);
        let guidance = if done_at_root {
            None
        } else {
            self.sampler
                .tree_started(&ctx)
                .map_err(|e| PlanError::Sampler {
                    strategy,
                    message: e.to_string(),
                })?
        };
        let started = Instant::now();
        let mut run = TreeRun {
            tree,
            phase,
            cycle,
            goals: Vec::new(),
            goal_extra: Vec::new(),
            best: None,
            iterations: 0,
            first: None,
            trivial: false,
            started,
            distance: UNREACHABLE,
            scanned: 0,
        };
        let goal_distance = run.goal_distance(self.problem);
        let flow = self.observer.tree_started(&TreeStarted {
            phase,
            iteration: self.iteration,
            root: run.tree.node(0),
            cycle_state: cycle.map(|c| c.0),
            tree: &run.tree,
            resumed: false,
            goal_distance,
        });
        note(&mut self.halt, flow);
        if let Some(g) = guidance {
            self.inference_seconds += g.seconds;
            let flow = self.observer.guidance(&GuidanceReady {
                phase,
                iteration: self.iteration,
                guidance: g,
            });
            note(&mut self.halt, flow);
        }
        self.close_root(&mut run, started);
        match self.advance(&mut run, None) {
            Ok(()) => Ok(run),
            // The termination stopped the run in a suffix tree that has a
            // goal: the caller makes a plan of what it has, and ends there.
            Err(_) if self.capped.is_some() && cycle.is_some() && run.first.is_some() => Ok(run),
            Err(e) => Err(e),
        }
    }

    /// Whether a tree is done at its root (a trivial suffix, or a
    /// first-feasible prefix whose start is a goal): it draws no sample,
    /// so it gets no guidance.
    fn done_at_root(&self, root: &Node, cycle: Option<(StateId, Point)>) -> bool {
        let problem = self.problem;
        let aut = &problem.automaton;
        let closure = stutter_states(aut, root.state, root.letter);
        match cycle {
            None => {
                self.budget.refine == 0
                    && (self.is_prefix_goal(root)
                        || closure
                            .iter()
                            .any(|&q| problem.is_goal_letter(q, root.letter)))
            }
            Some((q, _)) => {
                aut.has_transition(q, root.letter, q)
                    || closure
                        .iter()
                        .any(|&p| aut.has_transition(p, root.letter, q))
            }
        }
    }

    /// A new tree's root: a goal already (a prefix start that meets the
    /// task, a suffix root on a self-loop: trivial), and its stutter
    /// closure (where the root already meets more of the task than its own
    /// state says).
    fn close_root(&mut self, run: &mut TreeRun, started: Instant) {
        let problem = self.problem;
        let aut = &problem.automaton;
        let root = run.tree.node(0);
        match run.cycle {
            None if self.is_prefix_goal(root) => {
                self.goal(run, 0, started);
            }
            Some((q, _)) if aut.has_transition(q, root.letter, q) => {
                run.trivial = true;
                self.goal(run, 0, started);
            }
            _ => {}
        }
        // The root's stutter closure: where the start (or a suffix root)
        // already meets more of the task than its own state says.
        if !run.trivial {
            let mut s = std::mem::take(&mut self.scratch);
            s.best.clear();
            s.best.resize(aut.num_states(), None);
            let (x, letter) = (run.tree.node(0).point, run.tree.node(0).letter);
            self.add_closed(run, x, letter, &mut s, Some(0));
            let added = std::mem::take(&mut s.added);
            self.goals_among(run, &added, started);
            s.added = added;
            self.scratch = s;
        }
    }

    /// Grows `run` until its first goal plus `refine` iterations, or its
    /// budget; with `until_goals = Some(g)` (a resumed prefix tree), until it
    /// holds more than `g` goals or its budget is used up. Ends the tree
    /// (`tree_finished`).
    fn advance(&mut self, run: &mut TreeRun, until_goals: Option<usize>) -> Result<(), PlanError> {
        let started = run.started;
        let phase = run.phase;
        // Two budgets: `max_iterations` to the first goal, then `refine`
        // more, whatever the first one left (`--refine N` means N).
        let mut extra = 0u64;
        loop {
            if self.halt.is_some() {
                break;
            }
            if self.termination.has_conditions() {
                let progress = Progress {
                    phase,
                    iteration: self.iteration,
                    tree_iterations: run.iterations,
                    elapsed: self.run_started.elapsed(),
                };
                if let Some(reason) = self.termination.check(&progress) {
                    self.halt = Some(Stop::Requested {
                        reason: reason.to_string(),
                    });
                    self.capped = Some(reason);
                    break;
                }
            }
            if let Some(g) = until_goals {
                if run.goals.len() > g || run.iterations >= self.budget.max_iterations {
                    break;
                }
            } else if run.first.is_none() {
                if run.iterations >= self.budget.max_iterations {
                    break;
                }
            } else if run.trivial || extra >= self.budget.refine {
                break;
            } else {
                extra += 1;
                self.refine_iterations += 1;
            }
            self.iterate(run, started);
        }
        let flow = self.observer.tree_finished(&TreeFinished {
            phase,
            iteration: self.iteration,
            iterations: run.iterations,
            nodes: run.tree.len(),
            goals: run.goals.len(),
            tree: &run.tree,
        });
        note(&mut self.halt, flow);
        match self.halt.take() {
            Some(stop) => Err(self.stop_error(phase, stop)),
            None => Ok(()),
        }
    }

    /// Resumes the prefix tree after every suffix failed: the sampler
    /// prepares the tree again (its guidance may have moved on to a suffix
    /// tree), the observer is told, and the tree grows until a new goal.
    fn resume(&mut self, run: &mut TreeRun) -> Result<(), PlanError> {
        let problem = self.problem;
        let strategy = self.sampler.name();
        let ctx = SampleContext {
            problem,
            tree: &run.tree,
            phase: run.phase,
            cycle: run.cycle,
            explain: self.observer.reads_decisions(),
        };
        let guidance = self
            .sampler
            .tree_started(&ctx)
            .map_err(|e| PlanError::Sampler {
                strategy,
                message: e.to_string(),
            })?;
        let goal_distance = run.goal_distance(self.problem);
        let flow = self.observer.tree_started(&TreeStarted {
            phase: run.phase,
            iteration: self.iteration,
            root: run.tree.node(0),
            cycle_state: None,
            tree: &run.tree,
            resumed: true,
            goal_distance,
        });
        note(&mut self.halt, flow);
        if let Some(g) = guidance {
            self.inference_seconds += g.seconds;
            let flow = self.observer.guidance(&GuidanceReady {
                phase: run.phase,
                iteration: self.iteration,
                guidance: g,
            });
            note(&mut self.halt, flow);
        }
        let goals = run.goals.len();
        self.advance(run, Some(goals))
    }

    /// A lower bound on the suffix cycle of prefix goal `n`: 0 when it can
    /// stay (its state loops on its label, possibly through the stutter
    /// closure); otherwise the cycle must read another letter on some cycle
    /// of the automaton through its state, so it goes to a point with that
    /// label and back: twice the distance to the nearest such point.
    fn suffix_lower_bound(&self, n: &Node) -> f64 {
        let problem = self.problem;
        let aut = &problem.automaton;
        let q = n.state;
        let stays = aut.has_transition(q, n.letter, q)
            || stutter_states(aut, q, n.letter)
                .iter()
                .any(|&p| aut.has_transition(p, n.letter, q));
        if stays {
            return 0.0;
        }
        let reach = |a: StateId, b: StateId| a == b || aut.rho(a, b) != crate::buchi::UNREACHABLE;
        let nl = aut.buchi().props.len() + 1;
        let available = aut.available_letters();
        let mut best = f64::INFINITY;
        for l in (0..nl).filter(|&l| l != n.letter && available >> l & 1 == 1) {
            let on_cycle = (0..aut.num_states())
                .any(|p| reach(q, p) && aut.successors(p, l).iter().any(|&p2| reach(p2, q)));
            if on_cycle {
                best = best.min(problem.distance_to_letter(&n.point, l));
            }
        }
        if best.is_finite() { 2.0 * best } else { 0.0 }
    }

    /// A prefix goal: a feasible accepting state at a point from which its
    /// cycle can close in the workspace ([`Problem::is_goal_letter`]).
    fn is_prefix_goal(&self, n: &Node) -> bool {
        self.problem.is_goal_letter(n.state, n.letter)
    }

    fn goal(&mut self, run: &mut TreeRun, id: NodeId, started: Instant) {
        run.add_goal(id);
        let first = run.first.is_none();
        if first {
            run.first = Some(TreeStats {
                iterations: run.iterations,
                nodes: run.tree.len(),
                seconds: started.elapsed().as_secs_f64(),
            });
        }
        let flow = self.observer.goal_found(&GoalFound {
            phase: run.phase,
            iteration: self.iteration,
            node: id,
            cost: run.goal_cost(id),
            first,
        });
        note(&mut self.halt, flow);
    }

    /// One TL-RRT* iteration: sample, steer, extend with the cheapest valid
    /// parent for each reachable automaton state, rewire, detect goals.
    fn iterate(&mut self, run: &mut TreeRun, started: Instant) {
        let t0 = Instant::now();
        let problem = self.problem;
        self.iteration += 1;
        run.iterations += 1;
        let ctx = SampleContext {
            problem,
            tree: &run.tree,
            phase: run.phase,
            cycle: run.cycle,
            explain: self.observer.reads_decisions(),
        };
        let x_rand = self.sampler.sample(&ctx, &mut self.rng);
        if let Some(message) = self.sampler.failure() {
            // No point to use: the run ends here, with the sampler's message.
            self.failure = Some(message.clone());
            note(
                &mut self.halt,
                ControlFlow::Break(Stop::Requested { reason: message }),
            );
            return;
        }
        let nearest = run.tree.nearest(&x_rand);
        let x_near = run.tree.node(nearest).point;
        let x_new = steer(&x_near, &x_rand, problem.step());
        let x_new = problem.is_free(&x_new).then_some(x_new);
        let flow = self.observer.sampled(&Sampled {
            phase: run.phase,
            iteration: self.iteration,
            tree_iteration: run.iterations,
            x_rand,
            decision: self.sampler.decision(),
            nearest,
            tree: &run.tree,
            x_new,
        });
        note(&mut self.halt, flow);
        let outcome = match x_new {
            Some(x_new) => self.extend(run, x_new, nearest, started),
            None => Extension::NotFree,
        };
        let goal_distance = run.goal_distance(problem);
        let flow = self.observer.iteration_done(&IterationDone {
            phase: run.phase,
            tree: &run.tree,
            iteration: self.iteration,
            outcome,
            goal_distance,
            tree_size: run.tree.len(),
            best_cost: run.best_goal().map(|g| g.1),
            seconds: t0.elapsed().as_secs_f64(),
        });
        note(&mut self.halt, flow);
    }

    /// Goal nodes among `ids`: accepting prefix nodes, or nodes that close
    /// the suffix cycle.
    fn goals_among(&mut self, run: &mut TreeRun, ids: &[NodeId], started: Instant) {
        let problem = self.problem;
        let aut = &problem.automaton;
        // The nodes are copies of one point: one segment check to the root.
        let mut closes: Option<(Point, bool)> = None;
        for &id in ids {
            let n = run.tree.node(id);
            let is_goal = match run.cycle {
                None => self.is_prefix_goal(n),
                Some((q, root)) => {
                    aut.has_transition(n.state, n.letter, q)
                        && match closes {
                            Some((p, ok)) if p == n.point => ok,
                            _ => {
                                let ok = problem.segment_ok(&n.point, &root);
                                closes = Some((n.point, ok));
                                ok
                            }
                        }
                }
            };
            if is_goal {
                self.goal(run, id, started);
            }
        }
    }
}

/// The bit of state `q` in a mask of states: bit `min(q, 63)`, so bit 63
/// stands for every state from 63 up (a mask with it says nothing).
#[inline]
fn mask_bit(q: StateId) -> u64 {
    1 << q.min(63)
}

/// The states that re-reading `letter` reaches from `q` (not `q` itself
/// unless it is on a stutter cycle), in breadth-first order.
fn stutter_states(aut: &PlanningAutomaton, q: StateId, letter: Letter) -> Vec<StateId> {
    let mut seen = vec![false; aut.num_states()];
    let mut out = Vec::new();
    let mut at = 0;
    let mut frontier = vec![q];
    while at < frontier.len() {
        let p = frontier[at];
        at += 1;
        for &r in aut.successors(p, letter) {
            if !seen[r] {
                seen[r] = true;
                out.push(r);
                frontier.push(r);
            }
        }
    }
    out
}

/// Moves from `from` toward `to` by at most `step`.
pub fn steer(from: &Point, to: &Point, step: f64) -> Point {
    let d = to - from;
    let len = d.norm();
    if len <= step || len == 0.0 {
        *to
    } else {
        from + d * (step / len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::buchi::Buchi;
    use crate::buchi::{Cube, Edge, Guard};
    use crate::plan::PlanFile;
    use crate::problem::Scenario;
    use crate::sampling::{BiasedSampler, UniformSampler};

    /// `<> l1` by hand: 0 -!l1-> 0, 0 -l1-> 1, 1 -true-> 1.
    fn eventually_l1() -> Buchi {
        let g = |pos: u64, neg: u64| Guard {
            cubes: vec![Cube { pos, neg }],
        };
        Buchi {
            props: vec!["l1".into()],
            names: vec!["init".into(), "accept".into()],
            initial: 0,
            accepting: vec![false, true],
            edges: vec![
                vec![
                    Edge {
                        to: 0,
                        guard: g(0, 1),
                    },
                    Edge {
                        to: 1,
                        guard: g(1, 0),
                    },
                ],
                vec![Edge {
                    to: 1,
                    guard: Guard::tautology(),
                }],
            ],
        }
    }

    /// A cycle `1 -a-> 2 -b-> 1` needs the label to jump from `a` straight to
    /// `b` and back, which no workspace allows; stutters on the empty letter
    /// at 1 and 2 make it possible (`a, -, b, -, a`).
    fn corridor() -> Problem {
        corridor_from(None)
    }

    /// The corridor with `<> l1`, started at `start` when given.
    fn corridor_from(start: Option<Point>) -> Problem {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/corridor.toml"
        ))
        .expect("scenario");
        let mut sc = Scenario::from_toml_str(&text, "corridor.toml").expect("valid");
        if let Some(x) = start {
            sc.workspace.start = x;
        }
        Problem::new(
            sc.name,
            sc.formula,
            sc.workspace,
            eventually_l1(),
            sc.planner,
        )
        .expect("problem")
    }

    #[test]
    fn both_strategies_reach_the_goal_region() {
        let p = corridor();
        let budget = Budget {
            max_iterations: 20_000,
            refine: 0,
            max_suffix_trees: 1,
        };
        for s in [
            Box::new(UniformSampler) as Box<dyn Sampler>,
            Box::new(BiasedSampler::new(&p)),
        ] {
            let name = s.name();
            let mut planner = Planner::new(&p, s, NoopObserver, 3, budget);
            let out = planner.run().unwrap_or_else(|e| panic!("{name}: {e}"));
            // The accepting state is entered after reading l1 at some waypoint.
            assert!(
                out.plan.prefix.iter().any(|x| p.letter_at(x) == 1),
                "{name}: visits l1"
            );
            let file = PlanFile::new("c", "<> l1", name, 3, &out.plan, &out.stats);
            crate::check::check_plan(&p.workspace, "<> l1", &file)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(
                out.plan.suffix.len(),
                1,
                "{name}: accepting state loops on true"
            );
            eprintln!("{name}: {:?} cost {}", out.stats, out.plan.total);
        }
    }

    fn strategies(p: &Problem) -> [Box<dyn Sampler>; 2] {
        [Box::new(UniformSampler), Box::new(BiasedSampler::new(p))]
    }

    #[test]
    fn first_plans_stop_where_the_task_is_met() {
        // `<> l1`: the prefix ends inside l1 (its last node is the stutter
        // closure's accepting copy), not one step past it.
        let p = corridor();
        let budget = Budget {
            max_iterations: 20_000,
            refine: 0,
            max_suffix_trees: 1,
        };
        for s in strategies(&p) {
            let name = s.name();
            let out = Planner::new(&p, s, NoopObserver, 5, budget)
                .run()
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            let last = out.plan.prefix.last().expect("a prefix");
            assert_eq!(p.letter_at(last), 1, "{name}: ends in l1 at {last:?}");
            assert_eq!(out.plan.suffix_cost, 0.0, "{name}: stays in l1");
        }
        // Started inside l1 the task is met at the start: no iteration, length 0.
        let p = corridor_from(Some(Point::new(0.89, 0.49)));
        for s in strategies(&p) {
            let name = s.name();
            let out = Planner::new(&p, s, NoopObserver, 5, budget)
                .run()
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(out.stats.prefix.iterations, 0, "{name}");
            assert_eq!(out.plan.prefix_cost, 0.0, "{name}");
            let file = PlanFile::new("c", "<> l1", name, 5, &out.plan, &out.stats);
            crate::check::check_plan(&p.workspace, "<> l1", &file)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn refine_runs_its_own_budget_past_the_first_goal() {
        let p = corridor();
        let first = Planner::new(
            &p,
            Box::new(BiasedSampler::new(&p)),
            NoopObserver,
            9,
            Budget {
                max_iterations: 20_000,
                refine: 0,
                max_suffix_trees: 1,
            },
        )
        .run()
        .expect("plan");
        let f = first.stats.prefix.iterations;
        assert!(f > 0);
        // The first-goal budget is used up exactly at the first goal:
        // --refine 300 still gets its 300 iterations.
        let refined = Planner::new(
            &p,
            Box::new(BiasedSampler::new(&p)),
            NoopObserver,
            9,
            Budget {
                max_iterations: f,
                refine: 300,
                max_suffix_trees: 1,
            },
        )
        .run()
        .expect("plan");
        assert_eq!(refined.stats.prefix.iterations, f, "same first goal");
        assert_eq!(refined.stats.refine_iterations, 300);
        // The suffix is trivial (l1 loops on true): no tree, no refinement.
        assert_eq!(refined.stats.total_iterations, f + 300);
        assert!(refined.plan.prefix_cost <= first.plan.prefix_cost + 1e-12);
    }
}
