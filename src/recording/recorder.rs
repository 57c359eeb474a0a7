//! [`RerunRecorder`]: the planner observer that logs a run into a Rerun
//! recording. It keeps the run's state and hands each event to the parts
//! that log it: the tree log (`tree_log`, its Arrow columns in `columns`),
//! the overlay and labels (`overlay`, `labels`), the guidance (`guidance`),
//! the narration (`narration`) and the series and checkpoints (`series`).

use std::ops::ControlFlow;
use std::sync::Arc;

use rerun::external::arrow::array::{ArrayRef, BooleanArray, Float64Array, StringArray};
use rerun::{ComponentDescriptor, EntityPath, RecordingStream, SerializedComponentBatch};

use super::columns::Columns;
use super::guidance;
use super::metadata::{self, RecordedPlan, RunOutcome};
use super::narration::{self, Narration};
use super::overlay::{self, GraphStyle, Overlay, OverlaySketch, REWIRE_RADIUS};
use super::palette::{NEAREST, REWIRED_NEW, REWIRED_OLD, STEER, X_NEW, X_RAND, state_color};
use super::paths::{Entities, phase_name};
use super::scene::{self, SceneRef, xy};
use super::series::Series;
use super::tree_log::{FinishedTrees, Out, Outbox, TreeLayout, TreeLog};
use super::writer::Writer;
use super::{RunSpec, Shared};
use crate::plan::{Plan, StopReason};
use crate::planner::Stop;
use crate::planner::observer::{
    CONTINUE, Flow, GoalFound, GuidanceReady, IterationDone, NodeAdded, Observer, ObserverError,
    Paused, Rewired, Sampled, TreeFinished, TreeStarted,
};
use crate::problem::Problem;
use crate::sampling::sketch::{Datum, Frame};
use crate::sampling::{Decision, Names};
use crate::tree::{NodeId, Phase, Tree};
use crate::workspace::Point;

/// Counters of what a recorder logged (for benchmarks and reports).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RecorderStats {
    /// Iterations seen.
    pub iterations: u64,
    /// Node records written to tree entities (a node is written again when it changes).
    pub node_records: u64,
    /// Tree-entity rows written.
    pub tree_rows: u64,
}

/// The paths a recorder logs to directly, parsed once.
#[derive(Debug)]
struct Paths {
    entities: Entities,
    points: EntityPath,
    lines: EntityPath,
    log: EntityPath,
    /// `<S>/log/debug`: a debugging session's pauses.
    debug: EntityPath,
    why: EntityPath,
    phase: EntityPath,
    automaton: EntityPath,
    plan_best: EntityPath,
    plan_final: EntityPath,
    heatmap: EntityPath,
    state_weights: EntityPath,
}

impl Paths {
    fn new(strategy: &str) -> Paths {
        let e = Entities::of(strategy);
        let p = |s: &String| EntityPath::from(s.as_str());
        Paths {
            points: p(&e.points),
            lines: p(&e.lines),
            log: p(&e.log),
            debug: EntityPath::from(e.debug_log()),
            why: p(&e.why),
            phase: p(&e.phase),
            automaton: p(&e.automaton),
            plan_best: p(&e.plan_best),
            plan_final: p(&e.plan_final),
            heatmap: p(&e.heatmap),
            state_weights: p(&e.state_weights),
            entities: e,
        }
    }
}

/// How far the growing tree is, for [`RerunRecorder::recording_every`].
#[derive(Debug, Default)]
struct TreeProgress {
    had_goal: bool,
    goal_now: bool,
    best: Option<f64>,
    tree_iteration: u64,
}

/// What the recorder needs of the scene after the planner handed it over.
#[derive(Debug, Default)]
struct SceneInfo {
    state_names: Vec<String>,
    props: Vec<String>,
    region_labels: Vec<String>,
    width: f64,
    min: [f64; 2],
    max: [f64; 2],
    num_states: usize,
    /// The workspace's own labels (regions, start): anchors and texts.
    static_labels: Vec<([f32; 2], String)>,
    /// Workspace units per pixel of a workspace view as the recording opens.
    label_px: f32,
}

impl SceneInfo {
    fn names(&self) -> Names<'_> {
        Names {
            states: &self.state_names,
            props: &self.props,
            regions: &self.region_labels,
        }
    }
}

/// A planner [`Observer`] that logs the run into a Rerun recording under the
/// entity subtree of its strategy (see the [module documentation](super)).
///
/// Per iteration it does O(new + rewired) work and logs O(new + rewired) data
/// (times the bucket size, a constant); it never re-logs the whole tree.
/// Logging errors never panic: the first stops the run (the event returns
/// [`Stop::Failed`]) and is reported by
/// [`Recording::finish`](super::Recording::finish).
pub struct RerunRecorder {
    w: Writer,
    spec: RunSpec,
    layout: TreeLayout,
    paths: Paths,
    scene: SceneInfo,
    columns: Option<Columns>,
    /// The growing tree's log.
    tree: Option<TreeLog>,
    /// The run's finished trees.
    finished: FinishedTrees,
    /// The iteration the growing tree's entities were last logged at.
    tree_flushed_at: Option<u64>,
    /// When the last checkpoint was logged.
    checkpoint_at: std::time::Instant,
    /// Record every `every`-th iteration of a tree's refinement (1: all).
    every: u64,
    /// The growing tree's progress, for `every`: whether it had a goal before
    /// this iteration, its best goal cost, this iteration's number in the
    /// tree, and whether a goal was found in this iteration.
    progress: TreeProgress,
    /// The decision's numbers of this iteration (logged if it is recorded).
    data: Option<(&'static str, Vec<(&'static str, Datum)>)>,
    overlay: Overlay,
    narration: Narration,
    graph: GraphStyle,
    series: Series,
    time: Option<u64>,
    stats: RecorderStats,
    begun: bool,
    /// Whether this recorder stopped the run for a logging error already.
    stopped: bool,
    /// Why the run stopped early, if it did ([`Observer::stopped`]).
    stopped_for: Option<StopReason>,
    /// The growing tree's rows built and not sent yet.
    outbox: Outbox,
}

impl Drop for RerunRecorder {
    /// Sends what the growing tree's window holds: a recorder dropped in the
    /// middle of a tree (a run that stopped, replayed events) loses nothing
    /// it logged.
    fn drop(&mut self) {
        self.send_tree();
        self.w.flush();
    }
}

impl std::fmt::Debug for RerunRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RerunRecorder")
            .field("spec", &self.spec)
            .field("layout", &self.layout)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl RerunRecorder {
    pub(crate) fn new(
        rec: RecordingStream,
        spec: RunSpec,
        layout: TreeLayout,
        shared: Arc<Shared>,
    ) -> RerunRecorder {
        let paths = Paths::new(&spec.strategy);
        let columns = Columns::new();
        if columns.is_none() {
            shared.report("unexpected Arrow datatypes of Rerun's line strip components");
        }
        RerunRecorder {
            w: Writer::new(rec, shared),
            layout: layout.normalized(),
            finished: FinishedTrees::new(&paths.entities),
            series: Series::new(&paths.entities),
            spec,
            paths,
            scene: SceneInfo::default(),
            columns,
            tree: None,
            tree_flushed_at: None,
            checkpoint_at: std::time::Instant::now(),
            every: 1,
            progress: TreeProgress::default(),
            data: None,
            overlay: Overlay::default(),
            narration: Narration::default(),
            graph: GraphStyle::default(),
            time: None,
            stats: RecorderStats::default(),
            outbox: Outbox::default(),
            begun: false,
            stopped: false,
            stopped_for: None,
        }
    }

    /// Records only every `k`-th iteration of each tree's refinement (the
    /// iterations after its first goal), and every iteration in which the
    /// tree finds a goal or its best goal cost improves; every iteration up
    /// to a tree's first goal is recorded all the same. At an iteration
    /// recorded, the tree is as the planner has it (the changes of the
    /// iterations left out included); the overlay, the headline, the
    /// document and the plots are that iteration's; a finished tree is
    /// whole in the finished trees' entity. `k = 1` (the default) records
    /// every iteration.
    pub fn recording_every(mut self, k: u64) -> RerunRecorder {
        self.every = k.max(1);
        self
    }

    /// The iterations recorded: every `k`-th of a refinement (see
    /// [`RerunRecorder::recording_every`]).
    pub fn every(&self) -> u64 {
        self.every
    }

    /// The run this recorder logs.
    pub fn spec(&self) -> &RunSpec {
        &self.spec
    }

    /// What was logged so far.
    pub fn stats(&self) -> RecorderStats {
        self.stats
    }

    /// The tree layout in use (normalized).
    pub fn layout(&self) -> TreeLayout {
        self.layout
    }

    /// What an event returns: stop the run at the first logging error (it
    /// stays in the recording's first error for [`Recording::finish`](super::Recording::finish)).
    fn flow(&mut self) -> Flow {
        if self.stopped {
            return CONTINUE;
        }
        match self.w.shared.first_error() {
            Some(message) => {
                self.stopped = true;
                ControlFlow::Break(Stop::Failed(ObserverError {
                    observer: "recording",
                    message,
                }))
            }
            None => CONTINUE,
        }
    }

    /// Moves the time to `iteration`. The finished trees changed at the
    /// iteration ending now are logged first, once for it however many trees
    /// finished in it (the hover card shows a node's values only for an
    /// entity logged once at a time).
    fn at(&mut self, iteration: u64) {
        if self.time != Some(iteration) {
            if self.finished.pending {
                self.log_finished();
            }
            self.w.set_time(iteration);
            self.time = Some(iteration);
        }
    }

    fn log_finished(&mut self) {
        self.finished.log_goals(&self.w);
    }

    /// Logs the static scene (shared once per recording, then this strategy's
    /// own) and the run's metadata. The planner's [`Observer::problem`] calls
    /// this; call it directly when replaying events without a [`Problem`].
    pub fn begin(&mut self, scene: &SceneRef<'_>) {
        let b = scene.automaton.buchi();
        let ws = scene.workspace;
        self.scene = SceneInfo {
            state_names: b.names.clone(),
            props: b.props.clone(),
            region_labels: ws.regions.iter().map(|r| r.label.clone()).collect(),
            width: (ws.max.x - ws.min.x).max(ws.max.y - ws.min.y),
            min: [ws.min.x, ws.min.y],
            max: [ws.max.x, ws.max.y],
            num_states: scene.automaton.num_states(),
            static_labels: scene::static_labels(ws),
            label_px: blueprint_px(ws, self.w.shared.header.strategies.len()),
        };
        self.overlay.merge_distance = (0.012 * self.scene.width) as f32;
        if self.begun {
            return;
        }
        self.begun = true;
        scene::log_shared_once(&self.w.rec, &self.w.shared, scene, &self.w.shared.header);
        let r = scene::log_strategy_static(&self.w.rec, &self.paths.entities.strategy, scene);
        self.w.ok(r);
        let r = metadata::log_run_spec(&self.w.rec, &self.spec, scene.config);
        self.w.ok(r);
    }

    /// A strategy's guidance for a tree (see `guidance`): its heatmap, and
    /// its state weights as a bar chart and as the colours of the automaton
    /// graph's states (the chosen states still show in their marker colours).
    pub fn guidance(&mut self, ev: &GuidanceReady<'_>) {
        self.at(ev.iteration);
        let colors = guidance::log(
            &self.w,
            &self.paths.heatmap,
            &self.paths.state_weights,
            ev.guidance,
            self.scene.min,
            self.scene.max,
        );
        if let Some(mut colors) = colors {
            colors.resize(self.scene.num_states, [200, 200, 200, 255]);
            self.graph.base = colors;
            self.log_graph_style(false);
        }
    }

    fn log_graph_style(&mut self, reset: bool) {
        self.graph.log(
            &self.w,
            &self.paths.automaton,
            self.scene.num_states,
            &self.overlay.highlight,
            reset,
        );
    }

    fn log_text(&self, level: &str, text: &str) {
        narration::log_text(&self.w, &self.paths.log, level, text);
    }

    /// Logs the changed part of the growing tree at `iteration` (see
    /// `TreeLog::log`: its rows go out in chunks of a cell's rows).
    fn log_tree(&mut self, tree: &Tree, iteration: u64) {
        let Some(t) = self.tree.as_mut() else {
            return;
        };
        self.tree_flushed_at = self.time;
        let mut out = Out {
            w: &self.w,
            cols: self.columns.as_ref(),
            props: &self.scene.props,
            stats: &mut self.stats,
            outbox: &mut self.outbox,
        };
        t.log(&mut out, tree, iteration);
    }

    /// Every [`FLUSH_SECONDS`](super::FLUSH_SECONDS) (a file) or
    /// [`LIVE_FLUSH_SECONDS`](super::LIVE_FLUSH_SECONDS) (a live viewer,
    /// which also gets every row of the growing tree then): waits until
    /// everything logged so far is in the sinks, then logs a checkpoint:
    /// the iteration up to which the file holds everything, the growing
    /// tree's rows not sent yet aside (see `Series::checkpoint`). The wait
    /// keeps what is in flight to what one period logs.
    fn checkpoint(&mut self, iteration: u64) {
        let live = self.w.shared.live;
        let period = if live {
            4.0 * super::LIVE_FLUSH_SECONDS
        } else {
            super::FLUSH_SECONDS
        };
        if self.checkpoint_at.elapsed().as_secs_f64() < period {
            return;
        }
        self.checkpoint_at = std::time::Instant::now();
        if live {
            self.send_tree();
        } else {
            self.outbox.send_all(&self.w);
        }
        let whole = match self.tree.as_mut().and_then(TreeLog::oldest_pending) {
            Some(t) => (t - 1).max(0) as u64,
            None => iteration,
        };
        self.series.checkpoint(&self.w, whole.min(iteration));
    }

    /// Sends every row of the growing tree not sent yet (see
    /// `TreeLog::flush`), and the earlier trees' rows in the outbox.
    fn send_tree(&mut self) {
        self.hold_tree();
        self.outbox.send_all(&self.w);
    }

    /// Builds every row of the growing tree not sent yet into the outbox
    /// (the end of a tree: its last rows wait there for the next trees').
    fn hold_tree(&mut self) {
        if let Some(t) = self.tree.as_mut() {
            let mut out = Out {
                w: &self.w,
                cols: self.columns.as_ref(),
                props: &self.scene.props,
                stats: &mut self.stats,
                outbox: &mut self.outbox,
            };
            t.flush(&mut out);
        }
    }

    /// The workspace as the tree's cells cover it: `[x0, y0, x1, y1]` (a
    /// unit square around the origin before the scene is known).
    fn bounds(&self) -> [f64; 4] {
        let (min, max) = (self.scene.min, self.scene.max);
        if max[0] > min[0] && max[1] > min[1] {
            [min[0], min[1], max[0], max[1]]
        } else {
            [0.0, 0.0, 1.0, 1.0]
        }
    }

    /// Clears the per-iteration overlay (markers, labels, wedge, the chosen
    /// states in the graph): a finished tree or run shows without stale markers.
    fn clear_overlay(&mut self) {
        self.overlay
            .log_clear(&self.w, &self.paths.points, &self.paths.lines);
        self.narration.clear();
        self.log_graph_style(false);
    }

    /// The decision's own drawing (its markers, lines and the automaton
    /// states it chose) and its numbers as data, whatever the strategy.
    fn draw_decision(&mut self, decision: &dyn Decision, tree: &Tree) {
        let point_of = |id: NodeId| tree.nodes().get(id).map(|n| n.point);
        let s = &self.scene;
        let frame = Frame {
            point_of: &point_of,
            bounds: (
                Point::new(s.min[0], s.min[1]),
                Point::new(s.max[0], s.max[1]),
            ),
        };
        decision.sketch(&frame, &mut OverlaySketch(&mut self.overlay));
        self.data = decision.data();
    }

    /// Whether the iteration ending now is recorded (see
    /// [`RerunRecorder::recording_every`]).
    fn recorded(&self, ev: &IterationDone<'_>) -> bool {
        let p = &self.progress;
        self.every <= 1
            || !p.had_goal
            || p.goal_now
            || ev.best_cost.is_some_and(|c| p.best.is_none_or(|b| c < b))
            || p.tree_iteration.is_multiple_of(self.every)
    }

    /// A draw's numbers as data (e.g. C-1, C-2's), beside the "why" text,
    /// at `<S>/<entity>`.
    fn log_data(&mut self, entity: &str, data: &[(&'static str, Datum)]) {
        let mut values = rerun::AnyValues::default();
        for &(name, v) in data {
            let array: ArrayRef = match v {
                Datum::Flag(b) => Arc::new(BooleanArray::from(vec![b])),
                Datum::Number(x) => Arc::new(Float64Array::from(vec![x])),
            };
            values = values.with_component_from_data(name, array);
        }
        let path = EntityPath::from(self.paths.entities.data(entity));
        self.w.log(&path, &values);
    }
}

/// Workspace units per pixel of a workspace view at 1600 x 1000 as the
/// recording opens: the view shows the workspace and its margins
/// (`blueprint::VIEW_MARGIN`) over its height, about 920 pixels when it is
/// the only one, 460 in a comparison.
fn blueprint_px(ws: &crate::workspace::Workspace, views: usize) -> f32 {
    let side = (ws.max.x - ws.min.x).max(ws.max.y - ws.min.y);
    let height_px = if views > 1 { 460.0 } else { 920.0 };
    ((1.0 + 2.0 * super::blueprint::VIEW_MARGIN) * side / height_px) as f32
}

fn f32p(p: [f64; 2]) -> [f32; 2] {
    [p[0] as f32, p[1] as f32]
}

impl Observer for RerunRecorder {
    fn problem(&mut self, problem: &Problem) -> Flow {
        self.begin(&SceneRef::of(problem));
        self.flow()
    }

    fn guidance(&mut self, ev: &GuidanceReady<'_>) -> Flow {
        RerunRecorder::guidance(self, ev);
        self.flow()
    }

    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        self.at(ev.iteration);
        self.progress = TreeProgress::default();
        self.series.tree_size(&self.w, ev.tree.len());
        let mut t = TreeLog::new(&self.paths.entities, ev.phase, self.layout, self.bounds());
        // The root, or a resumed tree whole: every node it has is logged.
        for (id, node) in ev.tree.nodes().iter().enumerate() {
            t.add(id, node);
        }
        if ev.resumed {
            self.finished.uncollapse(&self.w, ev.phase);
        }
        // Which tree the growing tree's entities show (for readers).
        self.w.log_batches(
            &t.base,
            [SerializedComponentBatch::new(
                Arc::new(StringArray::from(vec![phase_name(ev.phase)])),
                ComponentDescriptor::partial("phase"),
            )],
        );
        self.tree = Some(t);
        // The root now, unless the tree before logged these entities at this
        // iteration (a suffix tree starts at the prefix's last iteration):
        // then with the first iteration's nodes, one row per iteration.
        if self.tree_flushed_at != Some(ev.iteration) {
            self.log_tree(ev.tree, ev.iteration);
        }
        let name = phase_name(ev.phase);
        self.w.log(
            &self.paths.phase,
            &rerun::StateChange::single(name.as_str()),
        );
        let line = narration::tree_started(ev, &self.scene.names());
        self.log_text(rerun::TextLogLevel::INFO, &line);
        self.series
            .tree_started(&self.w, ev.phase, ev.goal_distance);
        self.overlay.clear();
        self.narration.clear();
        self.log_graph_style(true);
        self.flow()
    }

    fn sampled(&mut self, ev: &Sampled<'_>) -> Flow {
        self.at(ev.iteration);
        self.overlay.clear();
        self.narration.clear();
        self.data = None;
        self.progress.tree_iteration = ev.tree_iteration;
        let x_rand = xy(&ev.x_rand);
        // x_new is usually x_rand itself (the step rarely cuts): one marker
        // saying so, not two labels on top of each other.
        self.overlay.point(x_rand, X_RAND, "x_rand");
        let nearest = ev
            .tree
            .nodes()
            .get(ev.nearest)
            .map(|n| [n.point.x, n.point.y]);
        if let Some(p) = nearest {
            self.overlay.point(f32p(p), NEAREST, "x_nearest");
            self.overlay
                .strip(&[f32p(p), x_rand], STEER, "steering toward x_rand");
        }
        if let Some(x) = &ev.x_new {
            // Drawn even when it is x_rand (the label then says `x_rand = x_new`).
            self.overlay.point(xy(x), X_NEW, "x_new");
        }
        self.draw_decision(ev.decision, ev.tree);
        self.narration.sampled(ev, &self.scene.names());
        self.flow()
    }

    fn node_added(&mut self, ev: &NodeAdded<'_>) -> Flow {
        self.at(ev.iteration);
        let Some(t) = self.tree.as_mut() else {
            return self.flow();
        };
        let id = ev.id;
        t.add(id, ev.node);
        self.narration.node_added(id as u32, ev.node.state as u32);
        let color = state_color(ev.node.state);
        let from = [ev.parent_point.x as f32, ev.parent_point.y as f32];
        // Which nodes it joins is in the iteration's document (`<S>/why`).
        self.overlay
            .strip(&[from, xy(&ev.node.point)], color, "new edge");
        self.flow()
    }

    fn rewired(&mut self, ev: &Rewired) -> Flow {
        self.at(ev.iteration);
        let Some(t) = self.tree.as_mut() else {
            return self.flow();
        };
        let (id, old, new) = (ev.node, ev.old_parent, ev.new_parent);
        if id >= t.len() || new >= t.len() {
            return self.flow();
        }
        // Its subtree's costs dropped too: marked at the iteration's end,
        // from the tree the planner lends then.
        t.mark_rewired(id as u32);
        let [p, old_p, new_p] = ev.points.map(|q| xy(&q));
        self.overlay.strip_w(
            &[old_p, p],
            REWIRED_OLD,
            format_args!("rewired: old #{old} -> #{id}"),
            REWIRE_RADIUS,
        );
        self.overlay.strip_w(
            &[new_p, p],
            REWIRED_NEW,
            format_args!(
                "rewired: new #{new} -> #{id} ({})",
                crate::util::Fixed(ev.new_cost, 4)
            ),
            REWIRE_RADIUS,
        );
        self.flow()
    }

    fn goal_found(&mut self, ev: &GoalFound) -> Flow {
        self.at(ev.iteration);
        let Some(t) = self.tree.as_mut() else {
            return self.flow();
        };
        t.goals.push((ev.node as u32, ev.cost));
        self.progress.goal_now = true;
        self.narration.goal(ev.node as u32, ev.cost);
        let line = narration::goal_found(ev);
        self.log_text(rerun::TextLogLevel::INFO, &line);
        self.flow()
    }

    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        self.at(ev.iteration);
        self.stats.iterations += 1;
        let recorded = self.recorded(ev);
        self.progress.had_goal |= self.progress.goal_now;
        self.progress.goal_now = false;
        if let Some(c) = ev.best_cost {
            self.progress.best = Some(self.progress.best.map_or(c, |b| b.min(c)));
        }
        if !recorded {
            self.series.skipped(ev);
            self.checkpoint(ev.iteration);
            return self.flow();
        }
        self.log_tree(ev.tree, ev.iteration);
        if let Some((entity, data)) = self.data.take() {
            self.log_data(entity, &data);
        }
        let suffix = self.tree.as_ref().is_some_and(|t| t.phase != Phase::Prefix);
        self.narration
            .explain_outcome(&ev.outcome, suffix, &self.scene.names());
        self.overlay
            .place_labels(self.scene.label_px, &self.scene.static_labels);
        self.overlay
            .log(&self.w, &self.paths.points, &self.paths.lines);
        self.narration
            .log(&self.w, &self.paths.log, &self.paths.why);
        self.log_graph_style(false);
        self.series.iteration(&self.w, ev);
        // Last: a checkpoint for this iteration means all of it is in the file.
        self.checkpoint(ev.iteration);
        self.flow()
    }

    fn tree_finished(&mut self, ev: &TreeFinished<'_>) -> Flow {
        self.at(ev.iteration);
        // The time series reaches the tree's last iteration (the tree size
        // is logged every iteration already).
        self.series.log_ms(&self.w);
        self.progress = TreeProgress::default();
        // No flush of the growing tree's entities: they are cleared now, and
        // the finished trees' entity gets the tree (exact costs, from the
        // tree the planner lends) when the time moves on.
        self.clear_overlay();
        self.hold_tree();
        if let Some(t) = self.tree.take() {
            let mut out = Out {
                w: &self.w,
                cols: self.columns.as_ref(),
                props: &self.scene.props,
                stats: &mut self.stats,
                outbox: &mut self.outbox,
            };
            self.finished.collapse(&mut out, &t, ev.tree);
        }
        let line = narration::tree_finished(ev);
        self.log_text(rerun::TextLogLevel::INFO, &line);
        self.flow()
    }

    fn plan_improved(&mut self, iteration: u64, plan: &Plan) -> Flow {
        self.at(iteration);
        overlay::log_best_plan(&self.w, &self.paths.plan_best, plan);
        self.series.plan_improved(&self.w, plan.total, iteration);
        self.log_text(rerun::TextLogLevel::INFO, &narration::plan_improved(plan));
        self.flow()
    }

    fn stopped(&mut self, iteration: u64, reason: &StopReason) -> Flow {
        self.at(iteration);
        self.log_text(rerun::TextLogLevel::WARN, &format!("stopped: {reason}"));
        self.stopped_for = Some(reason.clone());
        self.flow()
    }

    fn finished(&mut self, iteration: u64, plan: Option<&Plan>) -> Flow {
        self.at(iteration);
        if self.finished.pending {
            self.log_finished();
        }
        self.clear_overlay();
        self.series.log_plan_cost(&self.w, iteration);
        let outcome = match plan {
            Some(plan) => {
                overlay::log_final_plan(
                    &self.w,
                    &self.paths.plan_best,
                    &self.paths.plan_final,
                    plan,
                );
                self.log_text(rerun::TextLogLevel::INFO, &narration::finished(plan));
                RunOutcome::Planned(RecordedPlan::of(plan))
            }
            None => {
                self.log_text(rerun::TextLogLevel::WARN, "finished without a plan");
                RunOutcome::Failed
            }
        };
        self.w
            .log(&self.paths.phase, &rerun::StateChange::single("finished"));
        let r = metadata::log_run_result(
            &self.w.rec,
            &self.spec.strategy,
            iteration,
            &outcome,
            self.stopped_for.as_ref(),
        );
        self.w.ok(r);
        self.send_tree();
        self.w.flush();
        if let Err(e) = self.w.rec.flush_async() {
            self.w.report(e);
        }
        self.flow()
    }

    /// A debugger's pause: its line in `<S>/log/debug` at the iteration it
    /// names (earlier than now for a point replayed from the seed), then
    /// everything logged so far to the sinks (the growing tree's rows not
    /// sent yet included), so that a live viewer shows the run up to here.
    /// The rows are the ones a run without pauses logs; only their chunks
    /// differ.
    fn paused(&mut self, ev: &Paused<'_>) -> Flow {
        let now = self.time;
        self.w.set_time(ev.iteration);
        narration::log_text(
            &self.w,
            &self.paths.debug,
            rerun::TextLogLevel::INFO,
            ev.reason,
        );
        if let Some(t) = now {
            self.w.set_time(t);
        }
        self.send_tree();
        self.w.flush();
        // Bounded: a viewer that went away must not hang the prompt (what
        // it missed is reported at the end, as for any run).
        let _ = self
            .w
            .rec
            .flush_with_timeout(std::time::Duration::from_secs(1));
        self.flow()
    }
}
