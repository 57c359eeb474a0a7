//! The [`Debugger`]: an observer that wraps the run's own observers (the
//! recorder, the picture's collector) and, at the points where the run may
//! stop, checks the breakpoints; when one holds it tells the wrapped
//! observers ([`Observer::paused`]: a live viewer gets everything up to
//! here) and answers commands until one lets the run go on.
//!
//! The planner's thread waits inside the observer's call, so the planner
//! never knows: a session changes no draw, no tree and no plan, whatever
//! its breakpoints (only wall-clock figures). Going back (`back`, `goto` an
//! earlier iteration) replays the run from its seed with a fresh sampler
//! ([`Replay`]) in a second planner, without the wrapped observers (the
//! recording has those iterations already), until the point asked; from
//! there the session goes on in the replay, and hands back to the run
//! where it stands once the replay gets there.
//!
//! The points a run may stop at, in order: a tree's start, the end of
//! every iteration, a tree's end, a better plan, the end of the run (where
//! the session always stops). Events inside an iteration (the sample, the
//! nodes added, rewirings, goals) make the iteration's end stop.

use std::fmt::Write as _;
use std::ops::ControlFlow;

use super::command::{self, Breakpoint, Command, HELP, TreeKind};
use super::console::{Console, Input, Poll};
use crate::plan::Plan;
use crate::planner::observer::{
    CONTINUE, Extension, Flow, GoalFound, GuidanceReady, IterationDone, NodeAdded, Observer,
    Paused, Rewired, Sampled, Stop, TreeFinished, TreeStarted,
};
use crate::planner::{Planner, Termination};
use crate::problem::Problem;
use crate::recording::narration::{self, Narration};
use crate::sampling::{Names, Sampler};
use crate::tree::{NodeId, Phase, Tree};
use crate::util::Fixed;

/// The prompt.
pub const PROMPT: &str = "(nngtl) ";

/// What `goto cursor` answers: the rerun SDK this build logs with cannot
/// read the viewer's time cursor.
pub const GOTO_CURSOR: &str = "goto cursor: not available: the rerun 0.36 SDK nngtl logs with \
     cannot read (or set) the viewer's time cursor (the viewer's gRPC ViewerControlService \
     is not part of the SDK); read the iteration off the viewer's time panel and `goto K`";

/// How to run the run again from its seed, for `back` and `goto`.
pub struct Replay<'p> {
    /// A fresh sampler of the run's strategy, set up as the run's was.
    pub sampler: Box<dyn Fn() -> Result<Box<dyn Sampler>, String> + 'p>,
    /// The run's termination, afresh.
    pub termination: Box<dyn Fn() -> Termination + 'p>,
    /// The run's seed.
    pub seed: u64,
}

impl std::fmt::Debug for Replay<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Replay")
            .field("seed", &self.seed)
            .finish_non_exhaustive()
    }
}

/// How a session ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Ending {
    /// The run went to its end (with a plan or not).
    Ended,
    /// `quit` (or a second Ctrl-C) ended the run before its end.
    Quit {
        /// Where it stood.
        iteration: u64,
        /// In words.
        reason: String,
    },
}

/// Which point of the run a stop is at.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Kind {
    /// A tree started (or the prefix tree resumed).
    TreeStart,
    /// An iteration ended.
    #[default]
    Iteration,
    /// A tree finished.
    TreeEnd,
    /// The best plan improved.
    Plan,
    /// The run ended.
    End,
}

/// What happened since the last point the run could stop at.
#[derive(Clone, Debug, Default)]
struct Facts {
    kind: Kind,
    iteration: u64,
    phase: Option<Phase>,
    /// The label of the region the sample lies in.
    sample_label: Option<String>,
    /// Nodes added in an accepting state: (id, state).
    accepting: Vec<(NodeId, usize)>,
    rewired: usize,
    /// The failed check of an iteration that added nothing.
    nothing: Option<String>,
    /// The growing tree's best goal cost, before and after.
    best: Option<(Option<f64>, Option<f64>)>,
    /// A tree that started: which, whether resumed, its line.
    started: Option<(Phase, bool, String)>,
    goals: Vec<String>,
    finished: Option<String>,
    plan: Option<String>,
    end: Option<String>,
}

impl Facts {
    /// The run's events here, in words (what `next-event` stops at).
    fn events(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        out.extend(self.started.as_ref().map(|s| s.2.as_str()));
        out.extend(self.goals.iter().map(String::as_str));
        out.extend(self.finished.as_deref());
        out.extend(self.plan.as_deref());
        out.extend(self.end.as_deref());
        out
    }
}

/// What the session knows of one tree.
#[derive(Clone, Debug)]
struct TreeInfo {
    phase: Phase,
    iterations: u64,
    nodes: usize,
    goals: Vec<NodeId>,
    best: Option<f64>,
    finished: bool,
}

/// The last iteration's text, as the recording's panel has it.
#[derive(Clone, Debug)]
struct LastIteration {
    iteration: u64,
    headline: String,
    steps: String,
}

/// What one run (the run itself, or a replay) told the session so far.
#[derive(Debug, Default)]
struct RunState {
    /// Points passed (the index of the next).
    stops: u64,
    phase: Option<Phase>,
    tree_iteration: u64,
    narration: Narration,
    last: Option<LastIteration>,
    /// The growing tree's best goal cost so far.
    best: Option<f64>,
    trees: Vec<TreeInfo>,
    /// The last tree that finished (what `tree` and `node` read where no
    /// tree is growing).
    finished_tree: Option<(Phase, Tree)>,
    plan: Option<Plan>,
    pending: Facts,
}

impl RunState {
    fn tree_info(&mut self, phase: Phase) -> Option<&mut TreeInfo> {
        self.trees.iter_mut().rev().find(|t| t.phase == phase)
    }
}

/// How the run goes on after a command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    /// To the next breakpoint.
    Continue,
    /// To the end of iteration `until` (or a breakpoint before).
    Step { until: u64 },
    /// To the next event.
    NextEvent,
    /// To the end of this tree.
    Finish { phase: Phase },
    /// To the end of iteration `k` (0: the prefix tree's start).
    Goto { k: u64 },
}

/// A breakpoint and its number.
#[derive(Clone, Debug)]
struct Break {
    id: usize,
    what: Breakpoint,
    hits: u64,
}

/// What a prompt's last command asked.
enum Resume {
    Go,
    Quit(String),
    Replay(u64),
}

/// How a replay came back.
enum Back {
    /// At the point the run stands at.
    Here,
    Quit(String),
    Failed(String),
}

/// The session's state, shared by the run and its replays.
struct Core<'p, C> {
    problem: &'p Problem,
    console: C,
    replay: Option<Replay<'p>>,
    breaks: Vec<Break>,
    next_id: usize,
    mode: Mode,
    run: RunState,
    /// While replaying: the point (its index) where the run stands.
    horizon: Option<u64>,
    handed_back: bool,
    /// A `back` or `goto` typed during a replay: start another.
    restart: Option<u64>,
    /// The run's last iteration, once it ended.
    end: Option<u64>,
    quit: Option<(u64, String)>,
    input_ended: bool,
}

/// The observer of a debugging session (see the module documentation):
/// `inner` gets every event first, then the session looks at it.
pub struct Debugger<'p, O, C> {
    inner: O,
    core: Core<'p, C>,
    /// A stop the wrapped observers asked for in [`Observer::paused`],
    /// passed on at the next event.
    failed: Option<Stop>,
}

impl<O, C> std::fmt::Debug for Debugger<'_, O, C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Debugger")
            .field("breakpoints", &self.core.breaks.len())
            .field("mode", &self.core.mode)
            .finish_non_exhaustive()
    }
}

impl<'p, O: Observer, C: Console> Debugger<'p, O, C> {
    /// A session on a run of `problem` whose own observers are `inner`,
    /// talking through `console`; `replay` runs it again for `back` and
    /// `goto` (without it they say they cannot). The session starts paused
    /// at the prefix tree's start.
    pub fn new(problem: &'p Problem, inner: O, console: C, replay: Option<Replay<'p>>) -> Self {
        Debugger {
            inner,
            core: Core {
                problem,
                console,
                replay,
                breaks: Vec::new(),
                next_id: 1,
                mode: Mode::Goto { k: 0 },
                run: RunState::default(),
                horizon: None,
                handed_back: false,
                restart: None,
                end: None,
                quit: None,
                input_ended: false,
            },
            failed: None,
        }
    }

    /// The wrapped observers, the console and how the session ended.
    pub fn into_parts(self) -> (O, C, Ending) {
        let ending = match self.core.quit {
            Some((iteration, reason)) => Ending::Quit { iteration, reason },
            None => Ending::Ended,
        };
        (self.inner, self.core.console, ending)
    }

    /// A point the run may stop at: the session decides, the wrapped
    /// observers are told of a pause.
    fn stop(&mut self, flow: Flow, tree: Option<(Phase, &Tree)>) -> Flow {
        if flow.is_break() {
            return flow;
        }
        let (inner, failed) = (&mut self.inner, &mut self.failed);
        let mut notify = |p: &Paused<'_>| {
            if let ControlFlow::Break(stop) = inner.paused(p)
                && failed.is_none()
            {
                *failed = Some(stop);
            }
        };
        let flow = self.core.stop(tree, &mut notify);
        match self.failed.take() {
            Some(stop) if flow.is_continue() => ControlFlow::Break(stop),
            _ => flow,
        }
    }
}

impl<'p, O: Observer, C: Console> Observer for Debugger<'p, O, C> {
    fn problem(&mut self, problem: &Problem) -> Flow {
        self.inner.problem(problem)
    }

    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.tree_started(ev);
        self.core.tree_started(ev);
        self.stop(flow, Some((ev.phase, ev.tree)))
    }

    fn guidance(&mut self, ev: &GuidanceReady<'_>) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        self.inner.guidance(ev)
    }

    fn sampled(&mut self, ev: &Sampled<'_>) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.sampled(ev);
        self.core.sampled(ev);
        flow
    }

    fn node_added(&mut self, ev: &NodeAdded<'_>) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.node_added(ev);
        self.core.node_added(ev);
        flow
    }

    fn rewired(&mut self, ev: &Rewired) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.rewired(ev);
        self.core.run.pending.rewired += 1;
        flow
    }

    fn goal_found(&mut self, ev: &GoalFound) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.goal_found(ev);
        self.core.goal_found(ev);
        flow
    }

    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.iteration_done(ev);
        self.core.iteration_done(ev);
        self.stop(flow, Some((ev.phase, ev.tree)))
    }

    fn tree_finished(&mut self, ev: &TreeFinished<'_>) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.tree_finished(ev);
        self.core.tree_finished(ev);
        self.stop(flow, Some((ev.phase, ev.tree)))
    }

    fn plan_improved(&mut self, iteration: u64, plan: &Plan) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.plan_improved(iteration, plan);
        self.core.plan_improved(iteration, plan);
        self.stop(flow, None)
    }

    fn finished(&mut self, iteration: u64, plan: Option<&Plan>) -> Flow {
        if self.core.quit.is_some() {
            return CONTINUE;
        }
        let flow = self.inner.finished(iteration, plan);
        self.core.end = Some(iteration);
        self.core.finished(iteration, plan);
        // The session stops here whatever it is asked: the run is over, and
        // its plan stands.
        let _ = self.stop(CONTINUE, None);
        flow
    }

    fn paused(&mut self, ev: &Paused<'_>) -> Flow {
        self.inner.paused(ev)
    }
}

/// The observer of a replay: the session, without the run's observers.
struct ReplayObserver<'a, 'p, C> {
    core: &'a mut Core<'p, C>,
    notify: &'a mut dyn FnMut(&Paused<'_>),
    /// The replay is over (handed back, restarted, quit): events after it
    /// (the planner ends its trees) are not looked at.
    done: bool,
}

impl<C: Console> ReplayObserver<'_, '_, C> {
    fn stop(&mut self, tree: Option<(Phase, &Tree)>) -> Flow {
        let flow = self.core.stop(tree, self.notify);
        if flow.is_break() {
            self.done = true;
        }
        flow
    }
}

impl<C: Console> Observer for ReplayObserver<'_, '_, C> {
    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        if self.done {
            return CONTINUE;
        }
        self.core.tree_started(ev);
        self.stop(Some((ev.phase, ev.tree)))
    }

    fn sampled(&mut self, ev: &Sampled<'_>) -> Flow {
        if !self.done {
            self.core.sampled(ev);
        }
        CONTINUE
    }

    fn node_added(&mut self, ev: &NodeAdded<'_>) -> Flow {
        if !self.done {
            self.core.node_added(ev);
        }
        CONTINUE
    }

    fn rewired(&mut self, _ev: &Rewired) -> Flow {
        if !self.done {
            self.core.run.pending.rewired += 1;
        }
        CONTINUE
    }

    fn goal_found(&mut self, ev: &GoalFound) -> Flow {
        if !self.done {
            self.core.goal_found(ev);
        }
        CONTINUE
    }

    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        if self.done {
            return CONTINUE;
        }
        self.core.iteration_done(ev);
        self.stop(Some((ev.phase, ev.tree)))
    }

    fn tree_finished(&mut self, ev: &TreeFinished<'_>) -> Flow {
        if self.done {
            return CONTINUE;
        }
        self.core.tree_finished(ev);
        self.stop(Some((ev.phase, ev.tree)))
    }

    fn plan_improved(&mut self, iteration: u64, plan: &Plan) -> Flow {
        if self.done {
            return CONTINUE;
        }
        self.core.plan_improved(iteration, plan);
        self.stop(None)
    }

    fn finished(&mut self, iteration: u64, plan: Option<&Plan>) -> Flow {
        if self.done {
            return CONTINUE;
        }
        // The run's own end is a point a replay hands back at.
        self.core.finished(iteration, plan);
        let _ = self.stop(None);
        CONTINUE
    }
}

/// `s` for a count other than one.
fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

/// A cost, or `none`.
fn cost(c: Option<f64>) -> String {
    c.map_or_else(|| "none".to_string(), |c| Fixed(c, 4).to_string())
}

impl<'p, C: Console> Core<'p, C> {
    fn names(&self) -> Names<'p> {
        Names::of(self.problem)
    }

    // ---- what the events say

    fn tree_started(&mut self, ev: &TreeStarted<'_>) {
        let names = self.names();
        let run = &mut self.run;
        run.phase = Some(ev.phase);
        run.narration.clear();
        let best = match run.tree_info(ev.phase) {
            Some(t) if ev.resumed => {
                t.finished = false;
                t.best
            }
            _ => {
                run.trees.push(TreeInfo {
                    phase: ev.phase,
                    iterations: 0,
                    nodes: ev.tree.len(),
                    goals: Vec::new(),
                    best: None,
                    finished: false,
                });
                None
            }
        };
        run.best = best;
        let f = &mut run.pending;
        f.kind = Kind::TreeStart;
        f.iteration = ev.iteration;
        f.phase = Some(ev.phase);
        f.started = Some((ev.phase, ev.resumed, narration::tree_started(ev, &names)));
    }

    fn sampled(&mut self, ev: &Sampled<'_>) {
        let names = self.names();
        let problem = self.problem;
        let run = &mut self.run;
        run.narration.clear();
        run.narration.sampled(ev, &names);
        run.tree_iteration = ev.tree_iteration;
        run.pending.sample_label = problem
            .region_at(&ev.x_rand)
            .and_then(|r| problem.region_labels().get(r).cloned());
    }

    fn node_added(&mut self, ev: &NodeAdded<'_>) {
        self.run
            .narration
            .node_added(ev.id as u32, ev.node.state as u32);
        if self.problem.automaton.is_accepting(ev.node.state) {
            self.run.pending.accepting.push((ev.id, ev.node.state));
        }
    }

    fn goal_found(&mut self, ev: &GoalFound) {
        let run = &mut self.run;
        run.narration.goal(ev.node as u32, ev.cost);
        if let Some(t) = run.tree_info(ev.phase) {
            t.goals.push(ev.node);
        }
        run.pending.goals.push(narration::goal_found(ev));
    }

    fn iteration_done(&mut self, ev: &IterationDone) {
        let names = self.names();
        let run = &mut self.run;
        run.narration
            .explain_outcome(&ev.outcome, ev.phase != Phase::Prefix, &names);
        let headline = run.narration.text.clone();
        if !matches!(ev.outcome, Extension::Added { .. }) {
            let check = headline
                .find("nothing added")
                .map_or("nothing added", |i| &headline[i..]);
            let check = check.split("; ").next().unwrap_or(check);
            run.pending.nothing = Some(check.to_string());
        }
        run.last = Some(LastIteration {
            iteration: ev.iteration,
            headline,
            steps: run.narration.steps().to_string(),
        });
        if ev.best_cost != run.best {
            run.pending.best = Some((run.best, ev.best_cost));
            run.best = ev.best_cost;
        }
        let tree_iteration = run.tree_iteration;
        if let Some(t) = run.tree_info(ev.phase) {
            t.iterations = tree_iteration;
            t.nodes = ev.tree_size;
            t.best = ev.best_cost;
        }
        let f = &mut run.pending;
        f.kind = Kind::Iteration;
        f.iteration = ev.iteration;
        f.phase = Some(ev.phase);
    }

    fn tree_finished(&mut self, ev: &TreeFinished<'_>) {
        let run = &mut self.run;
        if let Some(t) = run.tree_info(ev.phase) {
            t.iterations = ev.iterations;
            t.nodes = ev.nodes;
            t.finished = true;
        }
        run.finished_tree = Some((ev.phase, ev.tree.clone()));
        let f = &mut run.pending;
        f.kind = Kind::TreeEnd;
        f.iteration = ev.iteration;
        f.phase = Some(ev.phase);
        f.finished = Some(narration::tree_finished(ev));
    }

    fn plan_improved(&mut self, iteration: u64, plan: &Plan) {
        let run = &mut self.run;
        run.plan = Some(plan.clone());
        let f = &mut run.pending;
        f.kind = Kind::Plan;
        f.iteration = iteration;
        f.phase = run.phase;
        f.plan = Some(narration::plan_improved(plan));
    }

    fn finished(&mut self, iteration: u64, plan: Option<&Plan>) {
        let run = &mut self.run;
        let f = &mut run.pending;
        f.kind = Kind::End;
        f.iteration = iteration;
        f.phase = run.phase;
        f.end = Some(match plan {
            Some(p) => narration::finished(p),
            None => "finished without a plan".to_string(),
        });
    }

    // ---- stopping

    /// A point the run may stop at (its facts gathered): hand back to the
    /// run if a replay got there, else stop if a breakpoint, the mode or
    /// the console says so, and answer commands until the run may go on.
    fn stop(&mut self, tree: Option<(Phase, &Tree)>, notify: &mut dyn FnMut(&Paused<'_>)) -> Flow {
        let index = self.run.stops;
        self.run.stops += 1;
        let facts = std::mem::take(&mut self.run.pending);
        if self.horizon == Some(index) {
            self.handed_back = true;
            return ControlFlow::Break(Stop::Requested {
                reason: "the replay is back where the run stands".into(),
            });
        }
        let mut reasons = self.reasons(&facts);
        match self.console.poll() {
            Poll::Run => {}
            Poll::Pause(why) => reasons.push(why),
            Poll::Quit(why) => return self.quit_now(&facts, why, notify),
        }
        if reasons.is_empty() && facts.kind != Kind::End {
            return CONTINUE;
        }
        let mut announce = true;
        loop {
            if announce {
                self.announce(&facts, &reasons, notify);
            }
            announce = false;
            self.console.running(false);
            match self.prompt(&facts, tree) {
                Resume::Go => {
                    self.console.running(true);
                    return CONTINUE;
                }
                Resume::Quit(why) => return self.quit_now(&facts, why, notify),
                Resume::Replay(k) if self.horizon.is_some() => {
                    self.restart = Some(k);
                    return ControlFlow::Break(Stop::Requested {
                        reason: format!("replaying to {k}"),
                    });
                }
                Resume::Replay(k) => match self.replay(k, index, notify) {
                    Back::Here => {
                        reasons = self.reasons(&facts);
                        if reasons.is_empty() && facts.kind != Kind::End {
                            self.console.running(true);
                            return CONTINUE;
                        }
                        announce = true;
                    }
                    Back::Quit(why) => return self.quit_now(&facts, why, notify),
                    Back::Failed(message) => self.console.print(&message),
                },
            }
        }
    }

    /// Why the run stops here: the breakpoints that hold, and the mode.
    fn reasons(&mut self, f: &Facts) -> Vec<String> {
        let names = self.names();
        let mut out = Vec::new();
        for b in &mut self.breaks {
            if let Some(why) = matches(&b.what, f, &names) {
                b.hits += 1;
                let kind = match b.what {
                    Breakpoint::BestCost => "watchpoint",
                    _ => "breakpoint",
                };
                out.push(format!("{why} ({kind} {})", b.id));
            }
        }
        let at_iteration = |k: u64| f.kind == Kind::Iteration && f.iteration == k;
        let done = match self.mode {
            Mode::Continue => None,
            Mode::Step { until } => {
                (f.kind == Kind::Iteration && f.iteration >= until).then(|| "step".to_string())
            }
            Mode::NextEvent => {
                let events = f.events();
                (!events.is_empty()).then(|| format!("next event: {}", events.join("; ")))
            }
            Mode::Finish { phase } => {
                (f.kind == Kind::TreeEnd && f.phase == Some(phase)).then(|| {
                    format!(
                        "finish: {}",
                        f.finished.as_deref().unwrap_or("tree finished")
                    )
                })
            }
            Mode::Goto { k: 0 } => f
                .started
                .as_ref()
                .is_some_and(|s| s.0 == Phase::Prefix && !s.1 && f.iteration == 0)
                .then(|| "the start".to_string()),
            Mode::Goto { k } if at_iteration(k) => Some(format!("goto {k}")),
            Mode::Goto { k } if f.kind == Kind::End => {
                Some(format!("goto {k}: the run ended before iteration {k}"))
            }
            Mode::Goto { .. } => None,
        };
        if let Some(why) = done {
            out.push(why);
            self.mode = Mode::Continue;
        }
        out
    }

    /// Says where the run stopped and why (the console, the viewer's log).
    fn announce(&mut self, f: &Facts, reasons: &[String], notify: &mut dyn FnMut(&Paused<'_>)) {
        let replayed = if self.horizon.is_some() {
            " (replayed from the seed)"
        } else {
            ""
        };
        let line = match (&f.end, reasons.is_empty()) {
            (Some(end), true) => format!("the run ended at {}: {end}", f.iteration),
            (Some(end), false) => format!(
                "the run ended at {}: {end}; {}",
                f.iteration,
                reasons.join("; ")
            ),
            (None, _) => format!(
                "paused at {}{replayed}: {}",
                f.iteration,
                reasons.join("; ")
            ),
        };
        let mut text = line.clone();
        if f.kind == Kind::Iteration
            && let Some(last) = &self.run.last
        {
            let _ = write!(text, "\n  {}", last.headline);
        }
        if f.kind == Kind::End {
            text.push_str("\n  (continue or quit ends the session; back N and goto K replay it)");
        }
        self.console.print(&text);
        notify(&Paused {
            iteration: f.iteration,
            reason: &line,
        });
    }

    /// Ends the run here (at its end: ends the session, the plan stands).
    fn quit_now(&mut self, f: &Facts, why: String, notify: &mut dyn FnMut(&Paused<'_>)) -> Flow {
        if f.kind == Kind::End {
            return CONTINUE;
        }
        self.quit = Some((f.iteration, why.clone()));
        if self.horizon.is_none() {
            let line = format!(
                "{why}: the run ends at iteration {}, without a plan",
                f.iteration
            );
            self.console.print(&line);
            notify(&Paused {
                iteration: f.iteration,
                reason: &line,
            });
        }
        ControlFlow::Break(Stop::Requested {
            reason: format!("{why} in the debugger"),
        })
    }

    /// Reads and answers commands until one lets the run go on.
    fn prompt(&mut self, f: &Facts, tree: Option<(Phase, &Tree)>) -> Resume {
        loop {
            let input = if self.input_ended {
                Input::End
            } else {
                self.console.read(PROMPT)
            };
            let line = match input {
                Input::Line(line) => line,
                Input::Quit(why) => return Resume::Quit(why),
                Input::End => {
                    if !self.input_ended {
                        self.input_ended = true;
                        self.console.print("(end of input: continue)");
                    }
                    self.mode = Mode::Continue;
                    return Resume::Go;
                }
            };
            let cmd = match command::parse(&line) {
                Ok(Some(cmd)) => cmd,
                Ok(None) => continue,
                Err(e) => {
                    self.console.print(&e.to_string());
                    continue;
                }
            };
            if let Some(resume) = self.command(cmd, f, tree) {
                return resume;
            }
        }
    }

    /// One command: `Some` when it lets the run go on (or ends it).
    fn command(&mut self, cmd: Command, f: &Facts, tree: Option<(Phase, &Tree)>) -> Option<Resume> {
        let ended = f.kind == Kind::End;
        let over = "the run has ended: nothing to run (back N and goto K replay it; quit ends)";
        match cmd {
            Command::Break(b) => self.add_break(b, f),
            Command::InfoBreak => self.info_break(),
            Command::Delete(None) => {
                let n = self.breaks.len();
                self.breaks.clear();
                self.console
                    .print(&format!("deleted {n} breakpoint{}", plural(n)));
            }
            Command::Delete(Some(id)) => match self.breaks.iter().position(|b| b.id == id) {
                Some(i) => {
                    let b = self.breaks.remove(i);
                    self.console.print(&format!("deleted {id}: {}", b.what));
                }
                None => self.console.print(&format!(
                    "delete {id}: there is no breakpoint {id} (`info break` lists them)"
                )),
            },
            Command::Step(n) if ended => self.console.print(&format!("step {n}: {over}")),
            Command::Step(n) => {
                self.mode = Mode::Step {
                    until: f.iteration.saturating_add(n),
                };
                return Some(Resume::Go);
            }
            Command::NextEvent if ended => self.console.print(&format!("next-event: {over}")),
            Command::NextEvent => {
                self.mode = Mode::NextEvent;
                return Some(Resume::Go);
            }
            Command::Continue => {
                self.mode = Mode::Continue;
                return Some(Resume::Go);
            }
            Command::Finish if ended => self.console.print(&format!("finish: {over}")),
            Command::Finish => match (f.kind, f.phase) {
                (Kind::TreeEnd | Kind::Plan, Some(phase)) => self.console.print(&format!(
                    "finish: the {phase} tree has finished; next-event goes on to the next"
                )),
                (_, Some(phase)) => {
                    self.mode = Mode::Finish { phase };
                    return Some(Resume::Go);
                }
                (_, None) => self.console.print("finish: no tree has started"),
            },
            Command::Pause => self
                .console
                .print(&format!("pause: already paused at {}", f.iteration)),
            Command::Why => self.why(f),
            Command::Tree => self.tree(f, tree),
            Command::Node(n) => self.node(n, tree),
            Command::Back(0) => self.console.print("back 0: already here"),
            Command::Back(n) => match f.iteration.checked_sub(n) {
                Some(k) => return self.travel(k, f),
                None => self.console.print(&format!(
                    "back {n}: the run is at iteration {0}; `back {0}` goes to its start",
                    f.iteration
                )),
            },
            Command::Goto(k) => return self.travel(k, f),
            Command::GotoCursor => self.console.print(GOTO_CURSOR),
            Command::Help => self.console.print(HELP),
            Command::Quit => return Some(Resume::Quit("quit".into())),
        }
        None
    }

    /// `back`, `goto`: to the end of iteration `k` (0: the start).
    fn travel(&mut self, k: u64, f: &Facts) -> Option<Resume> {
        let here = f.iteration;
        let at_start = f.kind == Kind::TreeStart && here == 0 && f.phase == Some(Phase::Prefix);
        if (k == here && f.kind == Kind::Iteration) || (k == 0 && at_start) {
            self.console
                .print(&format!("goto {k}: already at iteration {k}"));
            return None;
        }
        if k < here || (k == here && f.kind != Kind::Iteration) {
            return Some(Resume::Replay(k));
        }
        if let Some(end) = self.end
            && k > end
        {
            self.console.print(&format!(
                "goto {k}: past the run's end (it ended at iteration {end})"
            ));
            return None;
        }
        self.mode = Mode::Goto { k };
        Some(Resume::Go)
    }

    /// Replays the run from its seed to iteration `target`, the session
    /// going on in the replay until it is back at point `horizon`.
    fn replay(
        &mut self,
        mut target: u64,
        horizon: u64,
        notify: &mut dyn FnMut(&Paused<'_>),
    ) -> Back {
        loop {
            let Some(replay) = &self.replay else {
                return Back::Failed("back, goto: this session cannot replay its run".into());
            };
            let sampler = match (replay.sampler)() {
                Ok(s) => s,
                Err(e) => return Back::Failed(format!("cannot replay the run: {e}")),
            };
            let (termination, seed) = ((replay.termination)(), replay.seed);
            let run = std::mem::take(&mut self.run);
            let mode = std::mem::replace(&mut self.mode, Mode::Goto { k: target });
            self.horizon = Some(horizon);
            self.handed_back = false;
            self.restart = None;
            let problem = self.problem;
            let observer = ReplayObserver {
                core: self,
                notify: &mut *notify,
                done: false,
            };
            let result = Planner::new(problem, sampler, observer, seed, termination).run();
            self.horizon = None;
            self.run = run;
            if let Some((_, why)) = self.quit.take() {
                return Back::Quit(why);
            }
            if let Some(k) = self.restart.take() {
                target = k;
                continue;
            }
            if self.handed_back {
                return Back::Here;
            }
            self.mode = mode;
            let how = match result {
                Ok(_) => "with a plan".to_string(),
                Err(e) => e.to_string(),
            };
            return Back::Failed(format!(
                "the replay ended ({how}) before the point the run stands at: the run is not \
                 the same from its seed; staying where it stands"
            ));
        }
    }

    // ---- answers

    fn add_break(&mut self, b: Breakpoint, f: &Facts) {
        if let Breakpoint::SampleIn(label) = &b {
            let labels = self.problem.region_labels();
            if !labels.iter().any(|l| l == label) {
                let mut known: Vec<&str> = labels.iter().map(String::as_str).collect();
                known.dedup();
                self.console.print(&format!(
                    "{b}: the scenario has no region labelled {label} (its labels: {})",
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                ));
                return;
            }
        }
        let id = self.next_id;
        self.next_id += 1;
        let mut line = format!(
            "{} {id}: {b}",
            match b {
                Breakpoint::BestCost => "watchpoint",
                _ => "breakpoint",
            }
        );
        if let Breakpoint::Iteration(n) = b
            && n <= f.iteration
        {
            let _ = write!(
                line,
                " (the run is past it: it stops a replay, `back` or `goto`)"
            );
        }
        self.breaks.push(Break {
            id,
            what: b,
            hits: 0,
        });
        self.console.print(&line);
    }

    fn info_break(&mut self) {
        if self.breaks.is_empty() {
            self.console.print("no breakpoints");
            return;
        }
        let mut text = String::new();
        for b in &self.breaks {
            let _ = writeln!(
                text,
                "{}: {} (hit {} time{})",
                b.id,
                b.what,
                b.hits,
                plural(b.hits as usize)
            );
        }
        self.console.print(text.trim_end());
    }

    /// The current draw's headline and its steps, as the recording's
    /// "this iteration" panel says them (its Markdown emphasis aside).
    fn why(&mut self, f: &Facts) {
        let mut text = String::new();
        if f.kind != Kind::Iteration {
            for e in f.events() {
                let _ = writeln!(text, "{e}");
            }
        }
        match &self.run.last {
            None => text.push_str("no sample drawn yet"),
            Some(last) => {
                if f.kind != Kind::Iteration {
                    let _ = writeln!(text, "the last iteration, {}:", last.iteration);
                }
                let _ = writeln!(text, "{}", last.headline);
                for step in last.steps.lines() {
                    let _ = writeln!(text, "  {}", step.replace("**", ""));
                }
            }
        }
        self.console.print(text.trim_end());
    }

    /// The trees: sizes, best goals, states reached; the best plan.
    fn tree(&mut self, f: &Facts, lent: Option<(Phase, &Tree)>) {
        let names = self.names();
        let run = &self.run;
        let mut text = String::new();
        let shown = lent.or(run.finished_tree.as_ref().map(|(p, t)| (*p, t)));
        match shown {
            Some((phase, tree)) => {
                let info = run.trees.iter().rev().find(|t| t.phase == phase);
                let growing = info.is_some_and(|t| !t.finished);
                let iterations = info.map_or(0, |t| t.iterations);
                let goals = info.map_or(&[][..], |t| t.goals.as_slice());
                let _ = write!(
                    text,
                    "the {phase} tree, {}: {} node{} after {iterations} iteration{}; {} goal{}",
                    if growing { "growing" } else { "finished" },
                    tree.len(),
                    plural(tree.len()),
                    plural(iterations as usize),
                    goals.len(),
                    plural(goals.len())
                );
                let root = tree.node(0).point;
                let suffix = phase != Phase::Prefix;
                let best = goals
                    .iter()
                    .filter(|&&g| g < tree.len())
                    .map(|&g| {
                        let n = tree.node(g);
                        let extra = if suffix { (n.point - root).norm() } else { 0.0 };
                        (g, n.cost + extra)
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
                if let Some((g, c)) = best {
                    let _ = write!(text, ", the best #{g} at cost {}", Fixed(c, 4));
                }
                let mut count = vec![0usize; self.problem.automaton.num_states()];
                for n in tree.nodes() {
                    if let Some(c) = count.get_mut(n.state) {
                        *c += 1;
                    }
                }
                let reached: Vec<String> = count
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| **c > 0)
                    .map(|(q, c)| format!("{} ({c})", names.state(q)))
                    .collect();
                let _ = write!(text, "\n  states reached: {}", reached.join(", "));
            }
            None => text.push_str("no tree yet"),
        }
        let others: Vec<String> = run
            .trees
            .iter()
            .filter(|t| shown.is_none_or(|(p, _)| p != t.phase))
            .map(|t| {
                format!(
                    "{} ({}, {} iteration{}, {} node{}, {} goal{})",
                    t.phase,
                    if t.finished { "finished" } else { "growing" },
                    t.iterations,
                    plural(t.iterations as usize),
                    t.nodes,
                    plural(t.nodes),
                    t.goals.len(),
                    plural(t.goals.len())
                )
            })
            .collect();
        if !others.is_empty() {
            let _ = write!(text, "\n  the other trees: {}", others.join("; "));
        }
        match &run.plan {
            Some(p) => {
                let _ = write!(
                    text,
                    "\n  the best plan so far: total cost {} (prefix {}, suffix {})",
                    Fixed(p.total, 4),
                    Fixed(p.prefix_cost, 4),
                    Fixed(p.suffix_cost, 4)
                );
            }
            None => text.push_str("\n  no plan yet"),
        }
        if let Some(b) = f.best {
            let _ = write!(
                text,
                "\n  (its best goal cost changed here: {} -> {})",
                cost(b.0),
                cost(b.1)
            );
        }
        self.console.print(&text);
    }

    /// Node `id` of the tree here: point, state, label, cost, path to the root.
    fn node(&mut self, id: NodeId, lent: Option<(Phase, &Tree)>) {
        let names = self.names();
        let shown = lent.or(self.run.finished_tree.as_ref().map(|(p, t)| (*p, t)));
        let Some((phase, tree)) = shown else {
            self.console.print(&format!("node {id}: no tree yet"));
            return;
        };
        if id >= tree.len() {
            self.console.print(&format!(
                "node {id}: the {phase} tree has {} node{} (#0 to #{})",
                tree.len(),
                plural(tree.len()),
                tree.len() - 1
            ));
            return;
        }
        let n = tree.node(id);
        let goal = self
            .run
            .trees
            .iter()
            .rev()
            .find(|t| t.phase == phase)
            .is_some_and(|t| t.goals.contains(&id));
        let path = tree.path_to(id);
        let steps: Vec<String> = path
            .iter()
            .rev()
            .map(|&i| format!("#{i} {}", names.state(tree.node(i).state)))
            .collect();
        self.console.print(&format!(
            "node #{id} of the {phase} tree: at ({}, {}), state {}, label {}, cost {}{}\n  path to the root ({} node{}): {}",
            Fixed(n.point.x, 4),
            Fixed(n.point.y, 4),
            names.state(n.state),
            names.letter(n.letter),
            Fixed(n.cost, 4),
            if goal { " (a goal)" } else { "" },
            path.len(),
            plural(path.len()),
            steps.join(" <- ")
        ));
    }
}

/// Whether breakpoint `b` holds at a point with facts `f`, and why.
fn matches(b: &Breakpoint, f: &Facts, names: &Names<'_>) -> Option<String> {
    let iteration = f.kind == Kind::Iteration;
    match b {
        Breakpoint::Iteration(n) => {
            (iteration && f.iteration == *n).then(|| format!("iteration {n}"))
        }
        Breakpoint::SampleIn(l) => (iteration && f.sample_label.as_deref() == Some(l.as_str()))
            .then(|| format!("sample in {l}")),
        Breakpoint::StateAccepting => (!f.accepting.is_empty()).then(|| {
            let nodes: Vec<String> = f
                .accepting
                .iter()
                .map(|&(id, q)| format!("#{id} ({})", names.state(q)))
                .collect();
            format!(
                "node{} in an accepting state added: {}",
                plural(nodes.len()),
                nodes.join(", ")
            )
        }),
        Breakpoint::Goal => (!f.goals.is_empty()).then(|| f.goals.join("; ")),
        Breakpoint::Plan => f.plan.clone(),
        Breakpoint::Rewire => {
            (f.rewired > 0).then(|| format!("rewired {} node{}", f.rewired, plural(f.rewired)))
        }
        Breakpoint::NothingAdded => f.nothing.clone(),
        Breakpoint::Tree(kind) => f.started.as_ref().and_then(|(phase, _, line)| {
            let fits = match kind {
                TreeKind::Any => true,
                TreeKind::Prefix => *phase == Phase::Prefix,
                TreeKind::Suffix => *phase != Phase::Prefix,
            };
            fits.then(|| line.clone())
        }),
        Breakpoint::BestCost => f.best.and_then(|(old, new)| {
            let phase = f.phase?;
            Some(format!(
                "best goal cost of the {phase} tree {} -> {}",
                cost(old),
                cost(new)
            ))
        }),
    }
}
