//! [`Background`]: an observer that runs another one on a thread of its own,
//! so that what the observer does (a recorder formatting and encoding every
//! iteration) runs beside the planner instead of inside its iterations.
//!
//! The planner's events borrow its state: the growing tree, the sampler's
//! decision. The thread gets owned events instead, and keeps a replica of
//! the growing tree built from the events themselves: a tree's start lends
//! the tree whole (a copy goes to the thread, once per tree), then every
//! node added and every rewiring is applied to the replica with the same
//! [`Tree`] calls the planner made, in the same order, so the replica is the
//! planner's tree, bit for bit, whenever the observer reads it. The wrapped
//! observer sees the same events as it would on the planner's thread.
//!
//! Events go in batches (at least [`BATCH`] events, cut at the end of an
//! iteration, so that the thread always gets whole iterations) over a
//! channel of [`QUEUE`] batches:
//! the planner waits only when the observer is that far behind, which
//! bounds the memory the events in flight take. A stop the observer asks
//! for (a recording that cannot be written) reaches the planner at its next
//! event; [`Observer::finished`] waits until the thread has handled every
//! event, so that what the observer says of the run's end is the run's (so
//! does [`Observer::paused`], a debugger's pause: the batch goes at once). A
//! thread that cannot start leaves the observer on the planner's thread.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use super::observer::{
    CONTINUE, Extension, Flow, GoalFound, GuidanceReady, IterationDone, NodeAdded, Observer,
    ObserverError, Paused, Rewired, Sampled, Stop, TreeFinished, TreeStarted,
};
use crate::plan::{Plan, StopReason};
use crate::problem::Problem;
use crate::sampling::{Decision, Guidance};
use crate::tree::{Node, NodeId, Phase, Tree};
use crate::workspace::Point;

/// The fewest events in a batch sent to the thread (about 200 iterations;
/// the run's last batch may hold fewer).
pub const BATCH: usize = 1024;

/// Batches that may wait for the thread before the planner waits for it.
pub const QUEUE: usize = 16;

/// One event, owned.
enum Msg {
    TreeStarted {
        phase: Phase,
        iteration: u64,
        cycle_state: Option<usize>,
        tree: Box<Tree>,
        resumed: bool,
        goal_distance: Option<u32>,
    },
    Guidance {
        phase: Phase,
        iteration: u64,
        guidance: Box<Guidance>,
    },
    Sampled {
        phase: Phase,
        iteration: u64,
        tree_iteration: u64,
        x_rand: Point,
        decision: Box<dyn Decision + Send>,
        nearest: NodeId,
        x_new: Option<Point>,
    },
    NodeAdded {
        phase: Phase,
        iteration: u64,
        id: NodeId,
        node: Node,
        parent_point: Point,
    },
    Rewired(Rewired),
    GoalFound(GoalFound),
    IterationDone {
        phase: Phase,
        iteration: u64,
        outcome: Extension,
        goal_distance: Option<u32>,
        tree_size: usize,
        best_cost: Option<f64>,
        seconds: f64,
    },
    TreeFinished {
        phase: Phase,
        iteration: u64,
        iterations: u64,
        nodes: usize,
        goals: usize,
    },
    PlanImproved(u64, Box<Plan>),
    Stopped(u64, StopReason),
    Finished(u64, Option<Box<Plan>>),
    /// A debugger paused the run: the iteration, why.
    Paused(u64, String),
    /// Answer (with the first stop so far) once every event before is handled.
    Barrier(SyncSender<Option<Stop>>),
}

/// What the planner's thread and the observer's share: the first stop the
/// observer asked for, and whether there is one (read at every event).
#[derive(Debug, Default)]
struct Status {
    stopped: AtomicBool,
    stop: Mutex<Option<Stop>>,
}

impl Status {
    /// Keeps `stop` if it is the first.
    fn note(&self, stop: Stop) {
        if let Ok(mut s) = self.stop.lock()
            && s.is_none()
        {
            *s = Some(stop);
            self.stopped.store(true, Ordering::Release);
        }
    }

    /// The first stop, if any.
    fn first(&self) -> Option<Stop> {
        self.stop.lock().ok().and_then(|s| s.clone())
    }
}

/// The observer's side: the observer, the replica of the growing tree.
struct Worker<O> {
    inner: O,
    tree: Option<Tree>,
    status: Arc<Status>,
    /// The event stream did not fit the replica (a bug): events stop here.
    broken: bool,
}

impl<O: Observer> Worker<O> {
    /// Ends the forwarding: the events do not fit the replica.
    fn break_off(&mut self, what: &str) {
        self.broken = true;
        self.status.note(Stop::Failed(ObserverError {
            observer: "background observer",
            message: format!("the planner's events do not fit its tree: {what}"),
        }));
    }

    /// Handles one event: updates the replica, tells the observer.
    fn apply(&mut self, msg: Msg) {
        // Answered even when the events stopped fitting the replica.
        if let Msg::Barrier(done) = msg {
            let _ = done.send(self.status.first());
            return;
        }
        if self.broken {
            return;
        }
        let flow = match msg {
            Msg::TreeStarted { .. } | Msg::NodeAdded { .. } | Msg::Rewired(_) => self.change(msg),
            _ => self.tell(msg),
        };
        match flow {
            Ok(std::ops::ControlFlow::Break(stop)) => self.status.note(stop),
            Ok(std::ops::ControlFlow::Continue(())) => {}
            Err(what) => self.break_off(&what),
        }
    }

    /// An event that changes the tree: the replica changes as the
    /// planner's did (or the events do not fit it: what is wrong), then the
    /// observer is told.
    fn change(&mut self, msg: Msg) -> Result<Flow, String> {
        Ok(match msg {
            Msg::TreeStarted {
                phase,
                iteration,
                cycle_state,
                tree,
                resumed,
                goal_distance,
            } => {
                let tree = &*self.tree.insert(*tree);
                let Some(root) = tree.nodes().first() else {
                    return Err("a tree without a root".to_string());
                };
                self.inner.tree_started(&TreeStarted {
                    phase,
                    iteration,
                    root,
                    cycle_state,
                    tree,
                    resumed,
                    goal_distance,
                })
            }
            Msg::NodeAdded {
                phase,
                iteration,
                id,
                node,
                parent_point,
            } => {
                let fits = self
                    .tree
                    .as_ref()
                    .is_some_and(|t| id == t.len() && node.parent.is_some_and(|p| p < t.len()));
                match self.tree.as_mut() {
                    Some(t) if fits => {
                        t.add(node.clone());
                    }
                    _ => return Err(format!("node #{id} added out of order")),
                }
                self.inner.node_added(&NodeAdded {
                    phase,
                    iteration,
                    id,
                    node: &node,
                    parent_point,
                })
            }
            Msg::Rewired(ev) => {
                match self.tree.as_mut() {
                    Some(t) if ev.node < t.len() && ev.new_parent < t.len() => {
                        t.rewire(ev.node, ev.new_parent, ev.new_cost);
                    }
                    _ => return Err(format!("node #{} rewired unknown", ev.node)),
                }
                self.inner.rewired(&ev)
            }
            _ => CONTINUE,
        })
    }

    /// An event that reads the tree (or none): the observer is told.
    fn tell(&mut self, msg: Msg) -> Result<Flow, String> {
        Ok(match msg {
            Msg::Guidance {
                phase,
                iteration,
                guidance,
            } => self.inner.guidance(&GuidanceReady {
                phase,
                iteration,
                guidance: &guidance,
            }),
            Msg::Sampled {
                phase,
                iteration,
                tree_iteration,
                x_rand,
                decision,
                nearest,
                x_new,
            } => {
                let Some(tree) = self.tree.as_ref() else {
                    return Err("a sample before any tree".to_string());
                };
                self.inner.sampled(&Sampled {
                    phase,
                    iteration,
                    tree_iteration,
                    x_rand,
                    decision: &*decision,
                    nearest,
                    tree,
                    x_new,
                })
            }
            Msg::GoalFound(ev) => self.inner.goal_found(&ev),
            Msg::IterationDone {
                phase,
                iteration,
                outcome,
                goal_distance,
                tree_size,
                best_cost,
                seconds,
            } => {
                let Some(tree) = self.tree.as_ref() else {
                    return Err("an iteration before any tree".to_string());
                };
                self.inner.iteration_done(&IterationDone {
                    phase,
                    tree,
                    iteration,
                    outcome,
                    goal_distance,
                    tree_size,
                    best_cost,
                    seconds,
                })
            }
            Msg::TreeFinished {
                phase,
                iteration,
                iterations,
                nodes,
                goals,
            } => {
                let Some(tree) = self.tree.as_ref() else {
                    return Err("a tree finished before it started".to_string());
                };
                self.inner.tree_finished(&TreeFinished {
                    phase,
                    iteration,
                    iterations,
                    nodes,
                    goals,
                    tree,
                })
            }
            Msg::PlanImproved(iteration, plan) => self.inner.plan_improved(iteration, &plan),
            Msg::Stopped(iteration, reason) => self.inner.stopped(iteration, &reason),
            Msg::Finished(iteration, plan) => self.inner.finished(iteration, plan.as_deref()),
            Msg::Paused(iteration, reason) => self.inner.paused(&Paused {
                iteration,
                reason: &reason,
            }),
            Msg::Barrier(_) | Msg::TreeStarted { .. } | Msg::NodeAdded { .. } | Msg::Rewired(_) => {
                CONTINUE
            }
        })
    }
}

/// The thread's loop: every batch's events in order; the emptied batch goes
/// back for reuse.
fn run<O: Observer>(mut w: Worker<O>, rx: Receiver<Vec<Msg>>, back: SyncSender<Vec<Msg>>) -> O {
    for mut batch in rx {
        for msg in batch.drain(..) {
            w.apply(msg);
        }
        let _ = back.try_send(batch);
    }
    w.inner
}

/// Where the observer is.
enum State<O> {
    /// Not started: the thread starts at the first event (after
    /// [`Observer::problem`], which the observer gets here, on the
    /// planner's thread, since the problem is lent only then; a second
    /// run's `problem` brings the observer back here for it).
    Waiting(O),
    /// On its thread.
    Running {
        tx: SyncSender<Vec<Msg>>,
        back: Receiver<Vec<Msg>>,
        thread: JoinHandle<Option<O>>,
    },
    /// On the planner's thread (no thread could start).
    Inline(Worker<O>),
    /// Given back or gone.
    Done,
}

/// An observer that runs `O` on a thread of its own (see the module
/// documentation): `O` sees every event, in order, with a tree equal to the
/// planner's, a little later than the planner makes them.
pub struct Background<O: Observer + Send + 'static> {
    state: State<O>,
    buf: Vec<Msg>,
    status: Arc<Status>,
    /// Whether the planner was told of the stop already.
    told: bool,
}

impl<O: Observer + Send + 'static> std::fmt::Debug for Background<O> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let state = match &self.state {
            State::Waiting(_) => "waiting",
            State::Running { .. } => "running",
            State::Inline(_) => "inline",
            State::Done => "done",
        };
        f.debug_struct("Background")
            .field("state", &state)
            .field("events_buffered", &self.buf.len())
            .finish_non_exhaustive()
    }
}

impl<O: Observer + Send + 'static> Background<O> {
    /// `inner`, to run on a thread of its own from the first event on.
    pub fn new(inner: O) -> Background<O> {
        Background {
            state: State::Waiting(inner),
            buf: Vec::new(),
            status: Arc::default(),
            told: false,
        }
    }

    /// Starts the thread (or, if it cannot start, keeps the observer here).
    fn start(&mut self) {
        let State::Waiting(inner) = std::mem::replace(&mut self.state, State::Done) else {
            return;
        };
        let (tx, rx) = sync_channel::<Vec<Msg>>(QUEUE);
        let (back_tx, back) = sync_channel::<Vec<Msg>>(QUEUE + 2);
        let status = Arc::clone(&self.status);
        // The observer moves to the thread through a slot, so that it stays
        // here if the thread cannot start.
        let slot = Arc::new(Mutex::new(Some(inner)));
        let theirs = Arc::clone(&slot);
        let spawned = std::thread::Builder::new()
            .name("nngtl observer".into())
            .spawn(move || {
                let inner = theirs.lock().ok().and_then(|mut s| s.take());
                let worker = inner.map(|inner| Worker {
                    inner,
                    tree: None,
                    status,
                    broken: false,
                });
                worker.map(|w| run(w, rx, back_tx))
            });
        self.state = match spawned {
            Ok(handle) => {
                // The thread owns the observer from here (it may not have
                // taken it yet; it will, before reading any batch).
                drop(slot);
                State::Running {
                    tx,
                    back,
                    thread: handle,
                }
            }
            Err(_) => match slot.lock().ok().and_then(|mut s| s.take()) {
                Some(inner) => State::Inline(Worker {
                    inner,
                    tree: None,
                    status: Arc::clone(&self.status),
                    broken: false,
                }),
                None => State::Done,
            },
        };
    }

    /// Queues `msg`; a full batch goes to the thread when `boundary` (the
    /// end of an iteration) says it may.
    #[inline]
    fn push(&mut self, msg: Msg, boundary: bool) -> Flow {
        if let State::Waiting(_) = self.state {
            self.start();
        }
        match &mut self.state {
            State::Inline(w) => w.apply(msg),
            State::Running { .. } => {
                self.buf.push(msg);
                if boundary && self.buf.len() >= BATCH {
                    self.send();
                }
            }
            State::Waiting(_) | State::Done => {}
        }
        self.flow()
    }

    /// Sends the queued events to the thread.
    fn send(&mut self) {
        let State::Running { tx, back, .. } = &self.state else {
            return;
        };
        if self.buf.is_empty() {
            return;
        }
        let next = back
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH + 64));
        let batch = std::mem::replace(&mut self.buf, next);
        if tx.send(batch).is_err() {
            // The thread is gone (it panicked): what it was sent is lost.
            self.status.note(Stop::Failed(ObserverError {
                observer: "background observer",
                message: "its thread stopped".to_string(),
            }));
            self.buf.clear();
        }
    }

    /// Go on, unless the observer asked to stop (told once).
    #[inline]
    fn flow(&mut self) -> Flow {
        if self.told || !self.status.stopped.load(Ordering::Acquire) {
            return CONTINUE;
        }
        self.told = true;
        match self.status.first() {
            Some(stop) => std::ops::ControlFlow::Break(stop),
            None => CONTINUE,
        }
    }

    /// Waits until the thread handled every event so far.
    fn barrier(&mut self) {
        if !matches!(self.state, State::Running { .. }) {
            return;
        }
        let (done, wait) = sync_channel(1);
        self.buf.push(Msg::Barrier(done));
        self.send();
        let _ = wait.recv();
    }

    /// Stops the thread, once every event is handled, and gives the
    /// observer back (`None` if its thread panicked, or it was given back).
    pub fn into_inner(mut self) -> Option<O> {
        self.shut()
    }

    fn shut(&mut self) -> Option<O> {
        self.send();
        match std::mem::replace(&mut self.state, State::Done) {
            State::Waiting(o) => Some(o),
            State::Inline(w) => Some(w.inner),
            State::Running { tx, thread, .. } => {
                drop(tx);
                thread.join().ok().flatten()
            }
            State::Done => None,
        }
    }
}

impl<O: Observer + Send + 'static> Drop for Background<O> {
    fn drop(&mut self) {
        let _ = self.shut();
    }
}

impl<O: Observer + Send + 'static> Observer for Background<O> {
    fn problem(&mut self, problem: &Problem) -> Flow {
        // Lent only now: the observer gets it here, then moves to its
        // thread (a planner run again brings its observer back for it).
        if matches!(self.state, State::Running { .. })
            && let Some(o) = self.shut()
        {
            self.state = State::Waiting(o);
        }
        let flow = match &mut self.state {
            State::Waiting(o) => o.problem(problem),
            State::Inline(w) => w.inner.problem(problem),
            State::Running { .. } | State::Done => CONTINUE,
        };
        if let std::ops::ControlFlow::Break(stop) = flow {
            self.status.note(stop);
        }
        self.start();
        self.flow()
    }

    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        let msg = Msg::TreeStarted {
            phase: ev.phase,
            iteration: ev.iteration,
            cycle_state: ev.cycle_state,
            tree: Box::new(ev.tree.clone()),
            resumed: ev.resumed,
            goal_distance: ev.goal_distance,
        };
        self.push(msg, false)
    }

    fn guidance(&mut self, ev: &GuidanceReady<'_>) -> Flow {
        let msg = Msg::Guidance {
            phase: ev.phase,
            iteration: ev.iteration,
            guidance: Box::new(ev.guidance.clone()),
        };
        self.push(msg, false)
    }

    fn sampled(&mut self, ev: &Sampled<'_>) -> Flow {
        let msg = Msg::Sampled {
            phase: ev.phase,
            iteration: ev.iteration,
            tree_iteration: ev.tree_iteration,
            x_rand: ev.x_rand,
            decision: ev.decision.boxed(),
            nearest: ev.nearest,
            x_new: ev.x_new,
        };
        self.push(msg, false)
    }

    fn node_added(&mut self, ev: &NodeAdded<'_>) -> Flow {
        let msg = Msg::NodeAdded {
            phase: ev.phase,
            iteration: ev.iteration,
            id: ev.id,
            node: ev.node.clone(),
            parent_point: ev.parent_point,
        };
        self.push(msg, false)
    }

    fn rewired(&mut self, ev: &Rewired) -> Flow {
        self.push(Msg::Rewired(ev.clone()), false)
    }

    fn goal_found(&mut self, ev: &GoalFound) -> Flow {
        self.push(Msg::GoalFound(ev.clone()), false)
    }

    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        let msg = Msg::IterationDone {
            phase: ev.phase,
            iteration: ev.iteration,
            outcome: ev.outcome,
            goal_distance: ev.goal_distance,
            tree_size: ev.tree_size,
            best_cost: ev.best_cost,
            seconds: ev.seconds,
        };
        self.push(msg, true)
    }

    fn tree_finished(&mut self, ev: &TreeFinished<'_>) -> Flow {
        let msg = Msg::TreeFinished {
            phase: ev.phase,
            iteration: ev.iteration,
            iterations: ev.iterations,
            nodes: ev.nodes,
            goals: ev.goals,
        };
        self.push(msg, true)
    }

    fn plan_improved(&mut self, iteration: u64, plan: &Plan) -> Flow {
        self.push(Msg::PlanImproved(iteration, Box::new(plan.clone())), false)
    }

    fn stopped(&mut self, iteration: u64, reason: &StopReason) -> Flow {
        self.push(Msg::Stopped(iteration, reason.clone()), false)
    }

    fn finished(&mut self, iteration: u64, plan: Option<&Plan>) -> Flow {
        let msg = Msg::Finished(iteration, plan.map(|p| Box::new(p.clone())));
        let _ = self.push(msg, true);
        // What the observer says of the run's end is the run's: wait for it.
        self.barrier();
        self.flow()
    }

    fn paused(&mut self, ev: &Paused<'_>) -> Flow {
        // The batch goes now, whatever its size, and the debugger's prompt
        // waits until the observer sent what it holds (a live viewer then
        // shows everything up to here).
        let _ = self.push(Msg::Paused(ev.iteration, ev.reason.to_string()), false);
        self.barrier();
        self.flow()
    }
}
