//! [`RerunRecorder`]: the planner observer that logs a run into a Rerun recording.

use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rerun::external::arrow::array::{
    ArrayRef, BooleanArray, DictionaryArray, FixedSizeListArray, Float32Array, Float64Array,
    ListArray, StringArray, StructArray, UInt8Array, UInt16Array, UInt32Array,
};
use rerun::external::arrow::buffer::OffsetBuffer;
use rerun::external::arrow::datatypes::{DataType, Field, FieldRef, UInt8Type, UInt16Type};
use rerun::{
    ComponentDescriptor, EntityPath, Loggable as _, RecordingStream, SerializedComponentBatch,
};

use super::labels::Placer;
use super::metadata::{self, RecordedPlan, RunOutcome};
use super::palette::{self, state_color};
use super::scene::{self, Layer, SceneRef, lift, xy};
use super::{RunSpec, Shared, TIMELINE};
use crate::buchi::StateId;
use crate::plan::Plan;
use crate::planner::Stop;
use crate::planner::observer::Extension;
use crate::planner::observer::{CONTINUE, Flow, GuidanceReady, ObserverError};
use crate::planner::observer::{
    GoalFound, IterationDone, NodeAdded, Observer, Rewired, Sampled, TreeFinished, TreeStarted,
};
use crate::problem::Problem;
use crate::sampling::sketch::{Datum, Frame, Role, Sketch};
use crate::sampling::{Decision, Names};
use crate::tree::Phase;
use crate::tree::{NodeId, Tree};
use crate::workspace::{Point, SegmentFault};

/// How the tree is split into entities (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TreeLayout {
    /// Nodes per bucket entity (consecutive ids). `1` is one entity per node.
    pub bucket_size: usize,
    /// Nodes per sub-bucket of the open (newest) bucket; a divisor of
    /// `bucket_size`, which is rounded down to a multiple of it.
    pub tail_size: usize,
    /// Whether a rewiring re-logs the buckets of the whole subtree below the
    /// rewired node, so that every node's recorded cost is exact at every
    /// iteration: O(new + rewired + their subtrees) data per iteration, which
    /// grows with the tree (about 3x the bytes at 10k iterations).
    ///
    /// Without it (the default), an iteration logs O(new + rewired) data: a
    /// rewired node's descendants in buckets that did not change keep the cost
    /// they had when last logged (an upper bound of the true cost) until the end
    /// of their tree, when the finished trees' entity takes the tree with its
    /// exact costs. Ids, states, parents and edges are always exact.
    pub exact_costs: bool,
}

impl Default for TreeLayout {
    fn default() -> Self {
        TreeLayout {
            bucket_size: 64,
            tail_size: 32,
            exact_costs: false,
        }
    }
}

impl TreeLayout {
    fn normalized(self) -> TreeLayout {
        let bucket = self.bucket_size.max(1);
        // At most 64 sub-buckets, and the bucket a multiple of the tail.
        let tail = self.tail_size.clamp(1, bucket).max(bucket.div_ceil(64));
        let bucket = (bucket / tail).max(1) * tail;
        TreeLayout {
            bucket_size: bucket,
            tail_size: tail,
            exact_costs: self.exact_costs,
        }
    }
}

const NONE: u32 = u32::MAX;

#[derive(Clone, Copy, Debug)]
struct MNode {
    point: [f64; 2],
    state: u32,
    letter: u32,
    parent: u32,
    cost: f64,
}

/// Where a node is logged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Slot {
    Bucket(usize),
    Tail(usize),
}

/// What the recorder keeps of the growing tree besides the tree itself
/// (which the planner lends with its events): which nodes changed during
/// the current iteration, which recorded costs lag, and where the nodes are
/// logged.
#[derive(Debug)]
struct TreeLog {
    phase: Phase,
    /// Nodes the recorder knows of (ids `0..len`).
    len: usize,
    /// Nodes rewired in this iteration: their subtrees' costs dropped.
    rewired: Vec<u32>,
    /// Goals whose bucket is logged (later ones are logged with the tree, at
    /// the iteration's end).
    goals_logged: usize,
    /// Nodes changed in this iteration, each once (`dirty_flag`).
    dirty: Vec<u32>,
    dirty_flag: Vec<bool>,
    /// Buckets logged as closed so far.
    closed: usize,
    /// Whether the open bucket's sub-buckets hold data (need a clear when it closes).
    tails_live: bool,
    base: String,
    bucket_paths: Vec<EntityPath>,
    tail_paths: Vec<EntityPath>,
    open_path: EntityPath,
    goals_base: String,
    goals: Vec<(u32, f64)>,
    stack: Vec<u32>,
    slots: Vec<Slot>,
}

impl TreeLog {
    fn new(prefix: &str, phase: Phase, tails: usize) -> TreeLog {
        // The growing tree's entities are the same for every tree of a run:
        // the view's entity count does not grow with the number of trees.
        let base = format!("{prefix}/world/tree");
        TreeLog {
            phase,
            len: 0,
            rewired: Vec::new(),
            goals_logged: 0,
            dirty: Vec::new(),
            dirty_flag: Vec::new(),
            closed: 0,
            tails_live: false,
            tail_paths: (0..tails)
                .map(|j| EntityPath::from(format!("{base}/open/{j}")))
                .collect(),
            open_path: EntityPath::from(format!("{base}/open")),
            goals_base: format!("{prefix}/world/goals"),
            bucket_paths: Vec::new(),
            base,
            goals: Vec::new(),
            stack: Vec::new(),
            slots: Vec::new(),
        }
    }

    fn mark(&mut self, id: u32) {
        let i = id as usize;
        if !self.dirty_flag[i] {
            self.dirty_flag[i] = true;
            self.dirty.push(id);
        }
    }

    /// Makes room for nodes `0..len`.
    fn grow(&mut self, len: usize) {
        if len > self.len {
            self.len = len;
            self.dirty_flag.resize(len, false);
        }
    }

    /// After the iteration's rewires: every node below a rewired one has a
    /// lower cost now. With exact costs they are all logged now; else each
    /// keeps its recorded cost until its bucket is logged again (the rewired
    /// node itself is logged now either way).
    fn mark_rewired_subtrees(&mut self, tree: &Tree, exact: bool) {
        if !exact {
            self.rewired.clear();
            return;
        }
        let mut stack = std::mem::take(&mut self.stack);
        stack.clear();
        for &id in &self.rewired {
            stack.extend(tree.children(id as usize).iter().map(|&c| c as u32));
        }
        self.rewired.clear();
        while let Some(c) = stack.pop() {
            self.mark(c);
            stack.extend(tree.children(c as usize).iter().map(|&d| d as u32));
        }
        self.stack = stack;
    }
}

/// Reused buffers for the per-iteration overlay (no allocation per iteration
/// once warmed up, besides what Rerun's serialization needs).
#[derive(Debug, Default)]
struct Overlay {
    points: Vec<[f32; 2]>,
    point_colors: Vec<[u8; 4]>,
    point_labels: Vec<String>,
    point_radii: Vec<f32>,
    strip_points: Vec<[f32; 2]>,
    strip_lens: Vec<usize>,
    strip_colors: Vec<[u8; 4]>,
    strip_labels: Vec<String>,
    strip_radii: Vec<f32>,
    /// Markers closer than this (workspace units) share one label.
    merge_distance: f32,
    /// The iteration's headline (one log line).
    text: String,
    /// The iteration's steps in Markdown, and the page logged to `<S>/why`
    /// (the headline above them).
    doc: String,
    page: String,
    /// Goals found in this iteration: (node, cost).
    goals: Vec<(u32, f64)>,
    new_nodes: Vec<(u32, u32)>,
    rewired: usize,
    lines_live: bool,
    /// Automaton states the draw chose, for the graph: (state, radius, colour).
    highlight: Vec<(usize, f32, [u8; 4])>,
}

impl Overlay {
    fn clear(&mut self) {
        self.points.clear();
        self.point_colors.clear();
        self.point_labels.clear();
        self.point_radii.clear();
        self.strip_points.clear();
        self.strip_lens.clear();
        self.strip_colors.clear();
        self.strip_labels.clear();
        self.strip_radii.clear();
        self.text.clear();
        self.doc.clear();
        self.goals.clear();
        self.new_nodes.clear();
        self.rewired = 0;
        self.highlight.clear();
    }

    /// A marker. One at (about) the place of an earlier marker joins its
    /// label (`x_nearest = q_closest`) instead of printing over it.
    fn point(&mut self, p: [f32; 2], color: [u8; 4], label: &str) {
        let d = self.merge_distance;
        let near = |q: &[f32; 2]| (q[0] - p[0]).abs() <= d && (q[1] - p[1]).abs() <= d;
        let radius = match self.points.iter().rposition(near) {
            Some(i) => {
                let first = self.points.iter().position(near).unwrap_or(i);
                let l = &mut self.point_labels[first];
                l.push_str(" = ");
                l.push_str(label);
                self.point_labels.push(String::new());
                // Smaller, on top: the marker below shows as a ring.
                (self.point_radii[i] - 1.5).max(1.5)
            }
            None => {
                self.point_labels.push(label.to_string());
                MARKER_RADIUS
            }
        };
        self.points.push(p);
        self.point_colors.push(color);
        self.point_radii.push(radius);
    }

    fn strip(&mut self, pts: &[[f32; 2]], color: [u8; 4], label: String) {
        self.strip_w(pts, color, label, STRIP_RADIUS);
    }

    fn strip_w(&mut self, pts: &[[f32; 2]], color: [u8; 4], label: String, radius: f32) {
        self.strip_points.extend_from_slice(pts);
        self.strip_lens.push(pts.len());
        self.strip_colors.push(color);
        self.strip_labels.push(label);
        self.strip_radii.push(radius);
    }
}

/// Entity paths of one strategy, parsed once.
#[derive(Debug)]
struct Paths {
    prefix: String,
    points: EntityPath,
    lines: EntityPath,
    log: EntityPath,
    why: EntityPath,
    phase: EntityPath,
    automaton: EntityPath,
    tree_size: EntityPath,
    goal_distance: EntityPath,
    best_cost: EntityPath,
    iteration_ms: EntityPath,
    plan_cost: EntityPath,
    plan_best: EntityPath,
    plan_final: EntityPath,
    heatmap: EntityPath,
    finished: EntityPath,
    probabilities: EntityPath,
    checkpoint: EntityPath,
}

impl Paths {
    fn new(prefix: &str) -> Paths {
        let p = |s: &str| EntityPath::from(format!("{prefix}/{s}"));
        Paths {
            prefix: prefix.to_string(),
            points: p("world/iteration/points"),
            lines: p("world/iteration/lines"),
            log: p("log"),
            why: p("why"),
            phase: p("phase"),
            automaton: p("automaton"),
            tree_size: p("stats/tree_size"),
            goal_distance: p("stats/goal_distance"),
            best_cost: p("stats/best_cost"),
            iteration_ms: p("stats/iteration_ms"),
            plan_cost: p("stats/plan_cost"),
            plan_best: p("world/plan/best"),
            plan_final: p("world/plan/final"),
            heatmap: p("world/nn/heatmap"),
            finished: p("world/finished"),
            probabilities: p("nn/state_probabilities"),
            checkpoint: EntityPath::from(format!("meta/runs/{prefix}/checkpoint")),
        }
    }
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
    distance_sd: f64,
    heading_sd: f64,
    /// The problem's length scale: S-6's distances are fractions of it.
    length_scale: f64,
    num_states: usize,
    /// The workspace's own labels (regions, start): anchors and texts.
    static_labels: Vec<([f32; 2], String)>,
    /// Workspace units per pixel of a workspace view as the recording opens.
    label_px: f32,
}

/// Cached Arrow pieces of the tree's columns.
#[derive(Debug)]
struct Columns {
    strip_item_field: FieldRef,
    strip_point_field: FieldRef,
    d_strips: ComponentDescriptor,
    d_strip_classes: ComponentDescriptor,
    /// One struct column per node (`id`, `parent`, `cost`, `label`, and
    /// `phase` among the finished trees): the viewer's hover card shows an
    /// instance's data only for at most 3 per-instance components (strips,
    /// class ids, this), so the node's data is one of them.
    d_node: ComponentDescriptor,
    node_fields: [FieldRef; 5],
}

/// The Arrow field of the items of a fixed-size-list datatype.
fn fixed_item_field(dt: &DataType) -> Option<FieldRef> {
    match dt {
        DataType::FixedSizeList(f, 3) => Some(f.clone()),
        _ => None,
    }
}

impl Columns {
    fn new() -> Option<Columns> {
        let DataType::List(strip_item_field) = rerun::components::LineStrip3D::arrow_datatype()
        else {
            return None;
        };
        let strip_point_field = fixed_item_field(strip_item_field.data_type())?;
        if rerun::components::ClassId::arrow_datatype() != DataType::UInt16 {
            return None;
        }
        Some(Columns {
            strip_item_field,
            strip_point_field,
            d_strips: rerun::LineStrips3D::descriptor_strips(),
            d_strip_classes: rerun::LineStrips3D::descriptor_class_ids(),
            d_node: ComponentDescriptor::partial("node"),
            node_fields: [
                Arc::new(Field::new("id", DataType::UInt32, false)),
                Arc::new(Field::new("parent", DataType::UInt32, true)),
                Arc::new(Field::new("cost", DataType::Float64, false)),
                Arc::new(Field::new_dictionary(
                    "label",
                    DataType::UInt8,
                    DataType::Utf8,
                    false,
                )),
                Arc::new(Field::new_dictionary(
                    "phase",
                    DataType::UInt16,
                    DataType::Utf8,
                    false,
                )),
            ],
        })
    }
}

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

/// A planner [`Observer`] that logs the run into a Rerun recording under the
/// entity subtree of its strategy (see the [module documentation](super)).
///
/// Per iteration it does O(new + rewired) work and logs O(new + rewired) data
/// (times the bucket size, a constant); it never re-logs the whole tree.
/// Logging errors never panic: the first stops the run (the event returns
/// [`Stop::Failed`]) and is reported by
/// [`Recording::finish`](super::Recording::finish).
pub struct RerunRecorder {
    rec: RecordingStream,
    spec: RunSpec,
    layout: TreeLayout,
    shared: Arc<Shared>,
    paths: Paths,
    scene: SceneInfo,
    columns: Option<Columns>,
    tree: Option<TreeLog>,
    /// The run's finished trees (their entity is re-logged when one joins).
    finished: Vec<FinishedTree>,
    /// Whether `finished` changed since it was last logged (it is logged
    /// once per iteration, when the time moves on or the run ends).
    finished_pending: bool,
    /// Whether the finished trees' colour is logged.
    finished_styled: bool,
    /// The iteration the growing tree's entities were last logged at.
    tree_flushed_at: Option<u64>,
    overlay: Overlay,
    time: Option<u64>,
    /// The best plan's cost so far, and the iteration it was last logged at:
    /// re-logged every iteration, a step line from the first plan on.
    plan_cost: Option<(f64, u64)>,
    /// The growing tree's best-goal-cost series (`<S>/stats/best_cost/<phase>`).
    best_cost_path: Option<EntityPath>,
    graph_radii: Vec<f32>,
    /// Milliseconds and iterations since `stats/iteration_ms` was last logged.
    ms: (f64, u32),
    /// The automaton graph's node colours as last logged, and their base
    /// (state colours, or StateNet's probabilities) under the highlights.
    graph_colors: Vec<[u8; 4]>,
    graph_base: Vec<[u8; 4]>,
    last_checkpoint: Instant,
    checkpoints_off: bool,
    stats: RecorderStats,
    begun: bool,
    /// Whether this recorder stopped the run for a logging error already.
    stopped: bool,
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

use super::palette::{NEAREST, REWIRED_NEW, REWIRED_OLD, STEER, X_NEW, X_RAND};

const STATE_RADIUS: f32 = 10.0;
/// `stats/iteration_ms` is the mean of this many iterations.
const MS_WINDOW: u32 = 10;
/// Radius of the iteration's first marker (`x_rand`), in UI points.
const MARKER_RADIUS: f32 = 5.0;
/// The radius of the point a moved label sits on (too small to see).
const LABEL_ANCHOR_RADIUS: f32 = 0.1;
/// Width of the iteration's lines (steering, S-5, new edges), in UI points.
const STRIP_RADIUS: f32 = 1.2;
/// Width of rewired edges: thicker than the tree's (0.6) and the other lines.
const REWIRE_RADIUS: f32 = 2.2;

const GOAL_BUCKET: usize = 64;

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
            rec,
            spec,
            layout: layout.normalized(),
            shared,
            paths,
            scene: SceneInfo::default(),
            columns,
            tree: None,
            finished: Vec::new(),
            finished_pending: false,
            finished_styled: false,
            tree_flushed_at: None,
            overlay: Overlay::default(),
            time: None,
            plan_cost: None,
            best_cost_path: None,
            graph_radii: Vec::new(),
            ms: (0.0, 0),
            graph_colors: Vec::new(),
            graph_base: Vec::new(),
            last_checkpoint: Instant::now(),
            checkpoints_off: false,
            stats: RecorderStats::default(),
            begun: false,
            stopped: false,
        }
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

    fn report(&self, e: impl std::fmt::Display) {
        self.shared.report(e);
    }

    /// What an event returns: stop the run at the first logging error (it
    /// stays in the recording's first error for [`Recording::finish`](super::Recording::finish)).
    fn flow(&mut self) -> Flow {
        if self.stopped {
            return CONTINUE;
        }
        match self.shared.first_error() {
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

    fn ok<T>(&self, r: Result<T, rerun::RecordingStreamError>) {
        if let Err(e) = r {
            self.report(e);
        }
    }

    fn at(&mut self, iteration: u64) {
        if self.time != Some(iteration) {
            // The finished trees changed at the iteration ending now: logged
            // once for it, however many trees finished in it (the hover card
            // shows a node's values only for an entity logged once at a time).
            if self.finished_pending {
                self.log_finished();
            }
            self.rec.set_time_sequence(TIMELINE, iteration as i64);
            self.time = Some(iteration);
        }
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
            distance_sd: scene.config.distance_sd,
            heading_sd: scene.config.heading_sd,
            length_scale: scene.length_scale,
            num_states: scene.automaton.num_states(),
            static_labels: scene::static_labels(ws),
            label_px: blueprint_px(ws, self.shared.header.strategies.len()),
        };
        self.overlay.merge_distance = (0.012 * self.scene.width) as f32;
        if self.begun {
            return;
        }
        self.begun = true;
        scene::log_shared_once(&self.rec, &self.shared, scene, &self.shared.header);
        let r = scene::log_strategy_static(&self.rec, &self.paths.prefix, scene);
        self.ok(r);
        let r = metadata::log_run_spec(&self.rec, &self.spec, scene.config);
        self.ok(r);
    }

    /// A strategy's guidance for a tree: its heatmap as an image aligned
    /// with the workspace, its state weights as a bar chart and as the
    /// colours of the automaton graph's states.
    pub fn guidance(&mut self, ev: &GuidanceReady<'_>) {
        self.at(ev.iteration);
        let g = ev.guidance;
        let (w, h, heatmap) = g
            .heatmap
            .as_ref()
            .map_or((0, 0, &[][..]), |h| (h.width, h.height, &h.values[..]));
        let weights = g.state_weights.as_deref().unwrap_or(&[]);
        if w > 0 && h > 0 && heatmap.len() == w * h {
            // Scaled to the heatmap's maximum and see-through where it is
            // cold, so the tree stays visible and the predicted path stands out.
            let max = heatmap
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .fold(0.0f32, f32::max)
                .max(1e-6);
            let bg = palette::BACKGROUND;
            let mut rgb = Vec::with_capacity(w * h * 3);
            for &v in heatmap {
                let t = (v / max).clamp(0.0, 1.0);
                let a = (40.0 + 200.0 * t) / 255.0;
                let c = heat_color(t);
                rgb.extend(
                    (0..3).map(|i| (bg[i] as f32 * (1.0 - a) + c[i] as f32 * a).round() as u8),
                );
            }
            // A textured rectangle on the workspace, below everything. The
            // viewer draws meshes opaque: the colours are blended onto the
            // view's background here, as a see-through image would show them.
            let s = &self.scene;
            let (x0, y0, x1, y1) = (
                s.min[0] as f32,
                s.min[1] as f32,
                s.max[0] as f32,
                s.max[1] as f32,
            );
            let z = Layer::Heatmap.z();
            let r = self.rec.log(
                self.paths.heatmap.clone(),
                &rerun::Mesh3D::new([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]])
                    .with_triangle_indices([[0, 1, 2], [0, 2, 3]])
                    // Row 0 of the heatmap is the workspace's top (y max).
                    .with_vertex_texcoords([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
                    .with_albedo_texture(
                        rerun::datatypes::ImageFormat::rgb8([w as u32, h as u32]),
                        rgb,
                    ),
            );
            self.ok(r);
        } else if !heatmap.is_empty() {
            self.report(format!(
                "the heatmap of {} values is not {w} x {h}",
                heatmap.len()
            ));
        }
        if !weights.is_empty() {
            let r = self.rec.log(
                self.paths.probabilities.clone(),
                &rerun::BarChart::new(weights),
            );
            self.ok(r);
            // The graph's base colours become the probabilities (the
            // chosen states still show in their marker colours).
            self.graph_base = weights
                .iter()
                .map(|&p| {
                    let c = heat_color(p);
                    [c[0], c[1], c[2], 255]
                })
                .collect();
            self.graph_base
                .resize(self.scene.num_states, [200, 200, 200, 255]);
            self.log_graph_style(false);
        }
    }

    /// Every [`FLUSH_SECONDS`](super::FLUSH_SECONDS): waits until everything
    /// logged so far is in the sink, then logs a checkpoint. A checkpoint for
    /// iteration `k` in a file therefore means that the file holds everything up
    /// to iteration `k`: the place to look in an interrupted run's recording,
    /// whose last flush may be cut short (see [`super::RecordedRun::checkpoint`]).
    fn checkpoint(&mut self, iteration: u64) {
        if self.checkpoints_off
            || self.last_checkpoint.elapsed() < Duration::from_secs_f64(super::FLUSH_SECONDS)
        {
            return;
        }
        // Bounded wait: a live viewer that does not keep up (or is not there)
        // delays one checkpoint, then checkpoints stop; the data still flows.
        self.last_checkpoint = Instant::now();
        if self.rec.flush_with_timeout(Duration::from_secs(2)).is_err() {
            self.checkpoints_off = true;
            return;
        }
        let r = self.rec.log_serialized_batches(
            self.paths.checkpoint.clone(),
            false,
            [SerializedComponentBatch::new(
                Arc::new(rerun::external::arrow::array::UInt64Array::from(vec![
                    iteration,
                ])),
                ComponentDescriptor::partial("iteration"),
            )],
        );
        self.ok(r);
    }

    /// Moves the labels of the iteration's markers that would print over
    /// another label (or a marker, or a region's label) to a free place
    /// nearby: the label then sits on a tiny point of its own, in the
    /// marker's colour (see `labels`).
    fn place_labels(&mut self) {
        let o = &mut self.overlay;
        let discs: Vec<([f32; 2], f32)> = o
            .points
            .iter()
            .copied()
            .zip(o.point_radii.iter().copied())
            .collect();
        let mut placer = Placer::new(self.scene.label_px, &self.scene.static_labels, &discs);
        for i in 0..o.points.len() {
            if o.point_labels[i].is_empty() {
                continue;
            }
            let (p, r) = (o.points[i], o.point_radii[i]);
            let at = placer.place(p, r, &o.point_labels[i]);
            if at != p {
                let label = std::mem::take(&mut o.point_labels[i]);
                o.points.push(at);
                o.point_colors.push(o.point_colors[i]);
                o.point_radii.push(LABEL_ANCHOR_RADIUS);
                o.point_labels.push(label);
            }
        }
    }

    fn state_name(&self, q: usize) -> &str {
        self.scene.state_names.get(q).map_or("?", String::as_str)
    }

    /// Logs the changed part of the tree: every bucket holding a changed node,
    /// the buckets that just closed, the clear of the open sub-buckets.
    fn flush_tree(&mut self, tree: &Tree) {
        let Some(mut t) = self.tree.take() else {
            return;
        };
        self.tree_flushed_at = self.time;
        let k = self.layout.bucket_size;
        let tail = self.layout.tail_size;
        let n = t.len.min(tree.len());
        let get = |i: usize| tree.nodes().get(i).map(mnode);
        let closed_now = n / k;
        t.slots.clear();
        for b in t.closed..closed_now {
            t.slots.push(Slot::Bucket(b));
        }
        for &id in &t.dirty {
            let i = id as usize;
            let b = i / k;
            t.slots.push(if b < closed_now {
                Slot::Bucket(b)
            } else {
                Slot::Tail((i % k) / tail)
            });
        }
        for &id in &t.dirty {
            t.dirty_flag[id as usize] = false;
        }
        t.dirty.clear();
        t.slots.sort_unstable();
        t.slots.dedup();
        let just_closed = closed_now > t.closed;
        while t.bucket_paths.len() < closed_now {
            let b = t.bucket_paths.len();
            t.bucket_paths
                .push(EntityPath::from(format!("{}/{b}", t.base)));
        }
        let slots = std::mem::take(&mut t.slots);
        for &slot in &slots {
            let Slot::Bucket(b) = slot else { continue };
            let path = t.bucket_paths[b].clone();
            let (lo, hi) = (b * k, ((b + 1) * k).min(n));
            self.log_nodes(&path, Layer::Tree.z(), &[(&get, lo, hi, None)]);
        }
        if just_closed {
            t.closed = closed_now;
            if t.tails_live && k > 1 {
                let r = self
                    .rec
                    .log(t.open_path.clone(), &rerun::Clear::recursive());
                self.ok(r);
                t.tails_live = false;
            }
        }
        for &slot in &slots {
            let Slot::Tail(j) = slot else { continue };
            let lo = closed_now * k + j * tail;
            let hi = (lo + tail).min(n);
            if lo >= hi {
                continue;
            }
            let path = t.tail_paths[j].clone();
            self.log_nodes(&path, Layer::Tree.z(), &[(&get, lo, hi, None)]);
            t.tails_live = true;
        }
        t.slots = slots;
        // Goals in buckets too: a goal re-logs its bucket, not every goal so far.
        if t.goals_logged < t.goals.len() {
            let point = |i: usize| tree.nodes().get(i).map(|n| [n.point.x, n.point.y]);
            for b in t.goals_logged / GOAL_BUCKET..t.goals.len().div_ceil(GOAL_BUCKET) {
                let goals = &t.goals[b * GOAL_BUCKET..((b + 1) * GOAL_BUCKET).min(t.goals.len())];
                let (mut pts, mut labels) = (Vec::new(), Vec::new());
                push_goals(&point, goals, None, &mut pts, &mut labels);
                let path = EntityPath::from(format!("{}/{b}", t.goals_base));
                let r = self.rec.log(path, &goal_points(pts, labels, Layer::Goals));
                self.ok(r);
            }
            t.goals_logged = t.goals.len();
        }
        self.tree = Some(t);
    }

    /// A finished tree leaves the growing tree's entities (they are cleared
    /// for the next tree) and joins the run's finished trees: one entity
    /// (`<S>/world/finished/tree`, their goals `.../finished/goals`), drawn
    /// faded and below the growing tree. A view so holds few entities
    /// whatever the number of trees. Clears the growing tree's entities now
    /// and queues the tree; the finished trees' entity is logged once, when
    /// the time moves on (`log_finished`).
    fn collapse_tree(&mut self, t: &TreeLog, tree: &Tree) {
        for base in [&t.base, &t.goals_base] {
            let r = self
                .rec
                .log(EntityPath::from(base.as_str()), &rerun::Clear::recursive());
            self.ok(r);
        }
        self.finished.push(FinishedTree {
            phase: t.phase.to_string(),
            nodes: tree.nodes().iter().map(mnode).collect(),
            goals: t.goals.clone(),
        });
        self.finished_pending = true;
    }

    /// A resumed tree grows again: it leaves the finished trees, and its
    /// nodes go back to the growing tree's entities.
    fn uncollapse_tree(&mut self, phase: Phase) {
        let name = phase.to_string();
        self.finished.retain(|f| f.phase != name);
        self.finished_pending = true;
    }

    /// Logs every finished tree into the finished entities (or clears them),
    /// at the current iteration.
    fn log_finished(&mut self) {
        self.finished_pending = false;
        if self.finished.is_empty() {
            let r = self
                .rec
                .log(self.paths.finished.clone(), &rerun::Clear::recursive());
            self.ok(r);
            return;
        }
        let tree = self.paths.finished.join(&EntityPath::from("tree"));
        let finished = std::mem::take(&mut self.finished);
        let getters: Vec<_> = finished
            .iter()
            .map(|f| move |i: usize| f.nodes.get(i).copied())
            .collect();
        let parts: Vec<Part<'_>> = finished
            .iter()
            .zip(&getters)
            .map(|(f, get)| {
                let get: &dyn Fn(usize) -> Option<MNode> = get;
                (get, 0, f.nodes.len(), Some(f.phase.as_str()))
            })
            .collect();
        if !self.finished_styled {
            // Static: the rows of the finished trees hold their data only.
            self.finished_styled = true;
            let r = self.rec.log_static(
                tree.clone(),
                &rerun::LineStrips3D::update_fields().with_colors([palette::FINISHED_TREE]),
            );
            self.ok(r);
        }
        self.log_nodes(&tree, Layer::Finished.z(), &parts);
        let (mut pts, mut labels) = (Vec::new(), Vec::new());
        for f in &finished {
            let point = |i: usize| f.nodes.get(i).map(|n| n.point);
            push_goals(&point, &f.goals, Some(&f.phase), &mut pts, &mut labels);
        }
        let r = self.rec.log(
            self.paths.finished.join(&EntityPath::from("goals")),
            &goal_points(pts, labels, Layer::Finished),
        );
        self.ok(r);
        self.finished = finished;
    }

    /// Logs nodes `lo..hi` of each part's node list to `path` in one row:
    /// the edges to their parents (a root's edge is the point itself), the
    /// automaton state as the class id (the annotation context gives the
    /// colour, and the state's name on hover), the id, parent, cost and
    /// letter, and the part's phase when it has one (finished trees).
    fn log_nodes(&mut self, path: &EntityPath, z: f32, parts: &[Part<'_>]) {
        let Some(c) = &self.columns else { return };
        // Every node of a part is there (parts come from the tree or its
        // copy, `lo..hi` within it): a missing one would shift the columns.
        if parts
            .iter()
            .any(|&(get, lo, hi, _)| (lo..hi).any(|i| get(i).is_none()))
        {
            self.shared
                .report(format!("{path}: a node to log is missing"));
            return;
        }
        let count: usize = parts.iter().map(|p| p.2 - p.1).sum();
        let nodes = || {
            parts.iter().flat_map(|&(get, lo, hi, _)| {
                (lo..hi).filter_map(move |i| get(i).map(|n| (get, n)))
            })
        };
        let strip_values = FixedSizeListArray::new(
            c.strip_point_field.clone(),
            3,
            Arc::new(Float32Array::from_iter_values(nodes().flat_map(
                |(get, n)| {
                    let from = get(n.parent as usize).map_or(n.point, |p| p.point);
                    [
                        from[0] as f32,
                        from[1] as f32,
                        z,
                        n.point[0] as f32,
                        n.point[1] as f32,
                        z,
                    ]
                },
            ))),
            None,
        );
        let strips = ListArray::new(
            c.strip_item_field.clone(),
            OffsetBuffer::from_lengths(std::iter::repeat_n(2, count)),
            Arc::new(strip_values),
            None,
        );
        let classes: ArrayRef = Arc::new(UInt16Array::from_iter_values(
            nodes().map(|(_, n)| n.state.min(u16::MAX as u32) as u16),
        ));
        let ids = parts
            .iter()
            .flat_map(|&(_, lo, hi, _)| lo as u32..hi as u32);
        // The region label as the log names it ("none" outside every region
        // of the formula): one region numbering everywhere. Dictionary-coded:
        // the key is the letter (one byte a node), the values the names.
        let mut names = vec!["none"];
        names.extend(self.scene.props.iter().map(String::as_str));
        let labels = DictionaryArray::<UInt8Type>::try_new(
            UInt8Array::from_iter_values(nodes().map(|(_, n)| n.letter.min(255) as u8)),
            Arc::new(StringArray::from(names)),
        );
        let mut fields = vec![
            c.node_fields[0].clone(),
            c.node_fields[1].clone(),
            c.node_fields[2].clone(),
            c.node_fields[3].clone(),
        ];
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(UInt32Array::from_iter_values(ids)),
            Arc::new(UInt32Array::from_iter(
                nodes().map(|(_, n)| (n.parent != NONE).then_some(n.parent)),
            )),
            Arc::new(Float64Array::from_iter_values(nodes().map(|(_, n)| n.cost))),
        ];
        match labels {
            Ok(l) => columns.push(Arc::new(l)),
            Err(e) => {
                self.shared.report(format!("tree node labels: {e}"));
                return;
            }
        }
        if parts.iter().any(|p| p.3.is_some()) {
            // The finished trees' phases, dictionary-coded by part.
            fields.push(c.node_fields[4].clone());
            let keys = parts
                .iter()
                .enumerate()
                .flat_map(|(k, &(_, lo, hi, _))| std::iter::repeat_n(k as u16, hi - lo));
            let values: Vec<&str> = parts.iter().map(|p| p.3.unwrap_or("")).collect();
            match DictionaryArray::<UInt16Type>::try_new(
                UInt16Array::from_iter_values(keys),
                Arc::new(StringArray::from(values)),
            ) {
                Ok(p) => columns.push(Arc::new(p)),
                Err(e) => {
                    self.shared.report(format!("tree node phases: {e}"));
                    return;
                }
            }
        }
        let node = match StructArray::try_new(fields.into(), columns, None) {
            Ok(a) => a,
            Err(e) => {
                self.shared.report(format!("tree node columns: {e}"));
                return;
            }
        };
        let batches = [
            SerializedComponentBatch::new(Arc::new(strips), c.d_strips.clone()),
            SerializedComponentBatch::new(classes, c.d_strip_classes.clone()),
            SerializedComponentBatch::new(Arc::new(node), c.d_node.clone()),
        ];
        let r = self
            .rec
            .log_serialized_batches(path.clone(), false, batches);
        self.ok(r);
        self.stats.node_records += count as u64;
        self.stats.tree_rows += 1;
    }

    /// Logs the automaton graph's node colours and sizes where they changed:
    /// the base colours (the states' own, or StateNet's probabilities), with
    /// the states the current draw chose in their marker colours and larger.
    /// `reset` goes back to the states' own colours (a new tree).
    fn log_graph_style(&mut self, reset: bool) {
        let n = self.scene.num_states;
        if reset || self.graph_base.len() != n {
            self.graph_base = scene::graph_state_colors(n);
        }
        let mut changed = reset || self.graph_radii.len() != n || self.graph_colors.len() != n;
        self.graph_radii.resize(n, 0.0);
        self.graph_colors.resize(n, [0; 4]);
        let mut radii_changed = changed;
        for q in 0..n {
            let (r, c) = self.overlay.highlight.iter().filter(|h| h.0 == q).fold(
                (STATE_RADIUS, self.graph_base[q]),
                |a, h| {
                    if h.1 > a.0 { (h.1, h.2) } else { a }
                },
            );
            if self.graph_radii[q] != r {
                self.graph_radii[q] = r;
                radii_changed = true;
            }
            if self.graph_colors[q] != c {
                self.graph_colors[q] = c;
                changed = true;
            }
        }
        if changed {
            let r = self.rec.log(
                self.paths.automaton.clone(),
                &rerun::GraphNodes::update_fields().with_colors(self.graph_colors.iter().copied()),
            );
            self.ok(r);
        }
        if radii_changed {
            let r = self.rec.log(
                self.paths.automaton.clone(),
                &rerun::GraphNodes::update_fields().with_radii(
                    self.graph_radii
                        .iter()
                        .map(|&r| rerun::Radius::new_ui_points(r)),
                ),
            );
            self.ok(r);
        }
    }

    fn log_tree_size(&mut self, size: usize) {
        let r = self.rec.log(
            self.paths.tree_size.clone(),
            &rerun::Scalars::single(size as f64),
        );
        self.ok(r);
    }

    /// Logs the mean milliseconds per iteration since the last time, if any.
    fn log_ms(&mut self) {
        let (sum, n) = std::mem::take(&mut self.ms);
        if n > 0 {
            let r = self.rec.log(
                self.paths.iteration_ms.clone(),
                &rerun::Scalars::single(sum / n as f64),
            );
            self.ok(r);
        }
    }

    /// Logs the best plan's cost at `iteration`, once per iteration, once there is a plan.
    fn log_plan_cost(&mut self, iteration: u64) {
        let Some((cost, at)) = self.plan_cost else {
            return;
        };
        if at == iteration {
            return;
        }
        self.at(iteration);
        self.plan_cost = Some((cost, iteration));
        let r = self
            .rec
            .log(self.paths.plan_cost.clone(), &rerun::Scalars::single(cost));
        self.ok(r);
    }

    /// Clears the per-iteration overlay (markers, labels, wedge, the chosen
    /// states in the graph): a finished tree or run shows without stale markers.
    fn clear_overlay(&mut self) {
        for path in [self.paths.points.clone(), self.paths.lines.clone()] {
            let r = self.rec.log(path, &rerun::Clear::flat());
            self.ok(r);
        }
        self.overlay.clear();
        self.overlay.lines_live = false;
        self.log_graph_style(false);
    }

    fn log_text(&self, level: &str, text: &str) {
        let r = self.rec.log(
            self.paths.log.clone(),
            &rerun::TextLog::new(text).with_level(level),
        );
        self.ok(r);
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
            distance_sd: s.distance_sd * s.length_scale,
            heading_sd: s.heading_sd,
        };
        decision.sketch(&frame, &mut OverlaySketch(&mut self.overlay));
        if let Some((entity, data)) = decision.data() {
            self.log_data(entity, &data);
        }
    }

    /// Ends the iteration's headline and breakdown with what the planner made
    /// of the sample: the nodes added, or which check kept it from adding any.
    fn explain_outcome(&mut self, outcome: &Extension) {
        let suffix = self.tree.as_ref().is_some_and(|t| t.phase != Phase::Prefix);
        let o = &mut self.overlay;
        let s = &self.scene;
        let state = |q: u32| s.state_names.get(q as usize).map_or("?", String::as_str);
        let (short, long) = match *outcome {
            Extension::Added { nodes, rewired } => {
                // One node per automaton state reachable from a near node
                // with a valid segment, each from its cheapest parent.
                let mut long = "- **Extend.** Added".to_string();
                for &(id, q) in &o.new_nodes {
                    let _ = write!(long, " #{id} (`{}`)", state(q));
                }
                let mut short = format!("added {nodes} node{}", if nodes == 1 { "" } else { "s" });
                if rewired > 0 {
                    let _ = write!(short, ", rewired {rewired}");
                    let _ = write!(long, "; rewired {rewired} (a cheaper path through them)");
                }
                long.push('.');
                (short, long)
            }
            Extension::NotFree => (
                "nothing added: x_new is inside an obstacle".to_string(),
                "- **Extend.** Nothing added: `x_new` is inside an obstacle.".to_string(),
            ),
            Extension::Duplicate => (
                "nothing added: x_new is already a tree node".to_string(),
                "- **Extend.** Nothing added: `x_new` is the nearest node's own point.".to_string(),
            ),
            Extension::NoValidSegment { near, nearest } => {
                let region = |r: usize| s.region_labels.get(r).map_or("?", String::as_str);
                let (short, why) = match nearest {
                    Some(SegmentFault::Obstacle(_)) => (
                        "the step crosses an obstacle".to_string(),
                        "the segment from the nearest node crosses an obstacle".to_string(),
                    ),
                    Some(SegmentFault::Label(r)) => (
                        format!("the step would cross {} on the way", region(r)),
                        format!(
                            "the segment from the nearest node would change the label twice \
                             (through or around {}), and the label may change at most once \
                             per step (the paper's transition rule)",
                            region(r)
                        ),
                    ),
                    Some(SegmentFault::OutOfBounds) => (
                        "the step leaves the workspace".to_string(),
                        "the segment from the nearest node leaves the workspace".to_string(),
                    ),
                    None => (
                        "no near node has a valid segment".to_string(),
                        "the nearest node's own segment is valid but gives no state".to_string(),
                    ),
                };
                (
                    format!("nothing added: {short}"),
                    format!(
                        "- **Extend.** Nothing added: no valid segment (no obstacle, one label \
                         change at most) from the {near} near node{}; {why}.",
                        if near == 1 { "" } else { "s" }
                    ),
                )
            }
            Extension::NoTransition { valid } => (
                "nothing added: the automaton allows no move there".to_string(),
                format!(
                    "- **Extend.** Nothing added: {valid} near node{} could move to `x_new`, \
                     but the automaton has no transition from their states on their labels.",
                    if valid == 1 { "" } else { "s" }
                ),
            ),
        };
        let _ = write!(o.text, "; {short}");
        o.doc.push_str(&long);
        o.doc.push('\n');
        for &(g, c) in &o.goals {
            let _ = write!(o.text, "; goal #{g}");
            let _ = writeln!(
                o.doc,
                "- **Goal.** Node #{g} {} (cost {c:.4}).",
                if suffix {
                    "closes the cycle back to the suffix root"
                } else {
                    "is in an accepting state and can close a cycle there"
                }
            );
        }
        // The page: the headline, then the steps.
        o.page.clear();
        let _ = write!(o.page, "**{}**\n\n{}", o.text, o.doc);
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
        let path = EntityPath::from(format!("{}/{entity}", self.paths.prefix));
        let r = self.rec.log(path, &values);
        self.ok(r);
    }
}

/// The overlay as a decision's [`Sketch`]: a role's look comes from the palette.
struct OverlaySketch<'a>(&'a mut Overlay);

impl Sketch for OverlaySketch<'_> {
    fn point(&mut self, p: Point, role: Role, label: &str) {
        self.0.point(xy(&p), palette::role_color(role), label);
    }

    fn line(&mut self, points: &[Point], role: Role, label: &str) {
        let pts: Vec<[f32; 2]> = points.iter().map(xy).collect();
        self.0
            .strip(&pts, palette::role_color(role), label.to_string());
    }

    fn state(&mut self, q: StateId, role: Role) {
        // The goal largest, then q_closest's state, then the next states.
        let scale = match role {
            Role::Accepting => 2.0,
            Role::Closest => 1.6,
            _ => 1.4,
        };
        self.0
            .highlight
            .push((q, STATE_RADIUS * scale, palette::role_color(role)));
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

/// Radii in UI points: one value for all when they are equal (fewer bytes).
fn splat_or_each(radii: &[f32]) -> Vec<rerun::Radius> {
    match radii {
        [first, rest @ ..] if rest.iter().all(|r| r == first) => {
            vec![rerun::Radius::new_ui_points(*first)]
        }
        _ => radii
            .iter()
            .map(|&r| rerun::Radius::new_ui_points(r))
            .collect(),
    }
}

/// Goal markers: gold points labelled with their node and cost (shown on hover).
fn goal_points(pts: Vec<[f32; 2]>, labels: Vec<String>, layer: Layer) -> rerun::Points3D {
    let z = layer.z();
    rerun::Points3D::new(pts.into_iter().map(|p| lift(p, z)))
        .with_colors([palette::GOAL])
        .with_radii([rerun::Radius::new_ui_points(4.0)])
        .with_labels(labels)
        .with_show_labels(false)
}

/// Appends the markers of `goals` (node, cost) of a tree with `nodes`: their
/// points, and labels naming the node, its cost and, among the finished
/// trees, the tree's `phase`.
fn push_goals(
    point: &dyn Fn(usize) -> Option<[f64; 2]>,
    goals: &[(u32, f64)],
    phase: Option<&str>,
    pts: &mut Vec<[f32; 2]>,
    labels: &mut Vec<String>,
) {
    for &(g, c) in goals {
        let Some(p) = point(g as usize) else {
            continue;
        };
        pts.push(f32p(p));
        labels.push(match phase {
            Some(p) => format!("{p} goal #{g} (cost {c:.4})"),
            None => format!("goal #{g} (cost {c:.4})"),
        });
    }
}

/// Nodes `lo..hi` of a node list (by id: the growing tree's or a finished
/// tree's copy) and the list's phase when the entity holds several trees.
type Part<'a> = (
    &'a dyn Fn(usize) -> Option<MNode>,
    usize,
    usize,
    Option<&'a str>,
);

/// A tree node as the recorder logs it.
fn mnode(n: &crate::tree::Node) -> MNode {
    MNode {
        point: [n.point.x, n.point.y],
        state: n.state as u32,
        letter: n.letter as u32,
        parent: n.parent.map_or(NONE, |p| p as u32),
        cost: n.cost,
    }
}

/// A finished tree as the recorder keeps it (for the finished-trees entity).
#[derive(Debug)]
struct FinishedTree {
    phase: String,
    nodes: Vec<MNode>,
    goals: Vec<(u32, f64)>,
}

fn f32p(p: [f64; 2]) -> [f32; 2] {
    [p[0] as f32, p[1] as f32]
}

/// A perceptual-ish colour map for `v` in `[0, 1]` (dark blue, teal, yellow).
pub(crate) fn heat_color(v: f32) -> [u8; 3] {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    const STOPS: [[f32; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = v * 4.0;
    let i = (x as usize).min(3);
    let f = x - i as f32;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    [
        (a[0] + (b[0] - a[0]) * f) as u8,
        (a[1] + (b[1] - a[1]) * f) as u8,
        (a[2] + (b[2] - a[2]) * f) as u8,
    ]
}

/// The plan's prefix and suffix on `layer`.
fn plan_strips(plan: &Plan, layer: Layer) -> [Vec<[f32; 3]>; 2] {
    let z = layer.z();
    [&plan.prefix, &plan.suffix].map(|path| path.iter().map(|p| lift(xy(p), z)).collect())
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
        self.log_tree_size(ev.tree.len());
        let tails = self.layout.bucket_size / self.layout.tail_size;
        let mut t = TreeLog::new(&self.paths.prefix, ev.phase, tails);
        let root = ev.root;
        // The root, or a resumed tree whole: every node it has is logged.
        t.grow(ev.tree.len());
        for id in 0..ev.tree.len() {
            t.mark(id as u32);
        }
        if ev.resumed {
            self.uncollapse_tree(ev.phase);
        }
        // Which tree the growing tree's entities show (for readers).
        let r = self.rec.log_serialized_batches(
            EntityPath::from(t.base.as_str()),
            false,
            [SerializedComponentBatch::new(
                Arc::new(StringArray::from(vec![ev.phase.to_string()])),
                ComponentDescriptor::partial("phase"),
            )],
        );
        self.ok(r);
        self.tree = Some(t);
        // The root now, unless the tree before logged these entities at this
        // iteration (a suffix tree starts at the prefix's last iteration):
        // then with the first iteration's nodes, one row per iteration.
        if self.tree_flushed_at != Some(ev.iteration) {
            self.flush_tree(ev.tree);
        }
        let phase = match ev.phase {
            Phase::Prefix => "prefix".to_string(),
            Phase::Suffix(k) => format!("suffix {k}"),
        };
        let r = self.rec.log(
            self.paths.phase.clone(),
            &rerun::StateChange::single(phase.as_str()),
        );
        self.ok(r);
        let mut line = format!(
            "{} tree {} at ({:.3}, {:.3}) in state {}",
            phase,
            if ev.resumed {
                "resumed (every suffix failed for the goals so far; it grows for another goal), rooted"
            } else {
                "started"
            },
            root.point.x,
            root.point.y,
            self.state_name(root.state)
        );
        if let Some(q) = ev.cycle_state {
            let _ = write!(line, "; the cycle must return to {}", self.state_name(q));
        }
        self.log_text(rerun::TextLogLevel::INFO, &line);
        // The best goal cost is the growing tree's: one series per tree, so that
        // a new tree's series never joins the previous tree's.
        let path = EntityPath::from(format!("{}/{}", self.paths.best_cost, ev.phase));
        let r = scene::log_best_cost_style(
            &self.rec,
            &path,
            &self.spec.strategy,
            &ev.phase.to_string(),
        );
        self.ok(r);
        // The cost plots (markers) from the tree's first iteration on: a
        // value without a point (NaN) while the costs are not known.
        let r = self
            .rec
            .log(path.clone(), &rerun::Scalars::single(f64::NAN));
        self.ok(r);
        if self.plan_cost.is_none() {
            let r = self.rec.log(
                self.paths.plan_cost.clone(),
                &rerun::Scalars::single(f64::NAN),
            );
            self.ok(r);
        }
        // The tree's progress from its root on (a step line: no NaN in it).
        if let Some(d) = ev.goal_distance {
            let r = self.rec.log(
                self.paths.goal_distance.clone(),
                &rerun::Scalars::single(d as f64),
            );
            self.ok(r);
        }
        self.best_cost_path = Some(path);
        self.overlay.clear();
        self.log_graph_style(true);
        self.flow()
    }

    fn sampled(&mut self, ev: &Sampled<'_>) -> Flow {
        self.at(ev.iteration);
        self.overlay.clear();
        let x_rand = xy(&ev.x_rand);
        // x_new is usually x_rand itself (the step rarely cuts): one marker
        // saying so, not two labels on top of each other.
        let same = ev.x_new.is_some_and(|x| xy(&x) == x_rand);
        self.overlay.point(x_rand, X_RAND, "x_rand");
        let nearest = ev
            .tree
            .nodes()
            .get(ev.nearest)
            .map(|n| [n.point.x, n.point.y]);
        if let Some(p) = nearest {
            self.overlay.point(f32p(p), NEAREST, "x_nearest");
            self.overlay.strip(
                &[f32p(p), x_rand],
                STEER,
                "steering toward x_rand".to_string(),
            );
        }
        if let Some(x) = &ev.x_new {
            // Drawn even when it is x_rand (the label then says `x_rand = x_new`).
            self.overlay.point(xy(x), X_NEW, "x_new");
        }
        self.draw_decision(ev.decision, ev.tree);
        let names = Names {
            states: &self.scene.state_names,
            props: &self.scene.props,
            regions: &self.scene.region_labels,
        };
        let decision = ev.decision;
        let o = &mut self.overlay;
        let _ = write!(
            o.text,
            "[{} #{}] {}",
            ev.phase,
            ev.tree_iteration,
            decision.headline(&names)
        );
        decision.details(&names, &mut o.doc);
        let (x, y) = (ev.x_rand.x, ev.x_rand.y);
        let _ = match (&ev.x_new, same) {
            (Some(_), true) => writeln!(
                o.doc,
                "- **Steer.** `x_rand` ({x:.3}, {y:.3}) is within a step of the nearest node \
                 #{}: `x_new` = `x_rand`.",
                ev.nearest
            ),
            (Some(p), false) => writeln!(
                o.doc,
                "- **Steer.** `x_rand` ({x:.3}, {y:.3}) is over a step from the nearest node \
                 #{}: `x_new` ({:.3}, {:.3}), one step toward it.",
                ev.nearest, p.x, p.y
            ),
            (None, _) => writeln!(
                o.doc,
                "- **Steer.** `x_rand` ({x:.3}, {y:.3}); a step from the nearest node #{} \
                 toward it is inside an obstacle.",
                ev.nearest
            ),
        };
        self.flow()
    }

    fn node_added(&mut self, ev: &NodeAdded<'_>) -> Flow {
        self.at(ev.iteration);
        let Some(t) = self.tree.as_mut() else {
            return self.flow();
        };
        let id = ev.id;
        t.grow(id + 1);
        t.mark(id as u32);
        self.overlay
            .new_nodes
            .push((id as u32, ev.node.state as u32));
        let color = state_color(ev.node.state);
        let from = [ev.parent_point.x as f32, ev.parent_point.y as f32];
        // Which nodes it joins is in the iteration's document (`<S>/why`).
        self.overlay
            .strip(&[from, xy(&ev.node.point)], color, "new edge".to_string());
        self.flow()
    }

    fn rewired(&mut self, ev: &Rewired) -> Flow {
        self.at(ev.iteration);
        let Some(t) = self.tree.as_mut() else {
            return self.flow();
        };
        let (id, old, new) = (ev.node, ev.old_parent, ev.new_parent);
        if id >= t.len || new >= t.len {
            return self.flow();
        }
        // Its subtree's costs dropped too: marked at the iteration's end,
        // from the tree the planner lends then.
        t.mark(id as u32);
        t.rewired.push(id as u32);
        let [p, old_p, new_p] = ev.points.map(|q| xy(&q));
        self.overlay.rewired += 1;
        self.overlay.strip_w(
            &[old_p, p],
            REWIRED_OLD,
            format!("rewired: old #{old} -> #{id}"),
            REWIRE_RADIUS,
        );
        self.overlay.strip_w(
            &[new_p, p],
            REWIRED_NEW,
            format!("rewired: new #{new} -> #{id} ({:.4})", ev.new_cost),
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
        self.overlay.goals.push((ev.node as u32, ev.cost));
        let phase = t.phase;
        let line = format!(
            "{}goal in the {} tree: node #{} (cost {:.4})",
            if ev.first { "first " } else { "" },
            phase,
            ev.node,
            ev.cost
        );
        self.log_text(rerun::TextLogLevel::INFO, &line);
        self.flow()
    }

    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        self.at(ev.iteration);
        self.stats.iterations += 1;
        let exact = self.layout.exact_costs;
        if let Some(t) = self.tree.as_mut() {
            t.mark_rewired_subtrees(ev.tree, exact);
        }
        self.flush_tree(ev.tree);
        self.explain_outcome(&ev.outcome);
        self.place_labels();
        let o = &self.overlay;
        let r = self.rec.log(
            self.paths.points.clone(),
            // Each marker a little above the one before: a later marker at
            // the same place (a smaller one, drawn as a ring) is in front.
            &rerun::Points3D::new(
                o.points
                    .iter()
                    .enumerate()
                    .map(|(k, &p)| lift(p, Layer::Markers.nth(k))),
            )
            .with_colors(o.point_colors.iter().copied())
            .with_labels(o.point_labels.iter().map(String::as_str))
            .with_show_labels(true)
            .with_radii(splat_or_each(&o.point_radii)),
        );
        self.ok(r);
        if !o.strip_lens.is_empty() || o.lines_live {
            let mut strips = Vec::with_capacity(o.strip_lens.len());
            let mut at = 0;
            for (k, &len) in o.strip_lens.iter().enumerate() {
                let z = Layer::IterationLines.nth(k);
                strips.push(rerun::LineStrip3D::from_iter(
                    o.strip_points[at..at + len].iter().map(|&p| lift(p, z)),
                ));
                at += len;
            }
            let r = self.rec.log(
                self.paths.lines.clone(),
                &rerun::LineStrips3D::new(strips)
                    .with_colors(o.strip_colors.iter().copied())
                    .with_labels(o.strip_labels.iter().map(String::as_str))
                    .with_radii(splat_or_each(&o.strip_radii))
                    .with_show_labels(false),
            );
            self.ok(r);
        }
        self.overlay.lines_live = !self.overlay.strip_lens.is_empty();
        let text = std::mem::take(&mut self.overlay.text);
        self.log_text(rerun::TextLogLevel::DEBUG, &text);
        self.overlay.text = text;
        let r = self.rec.log(
            self.paths.why.clone(),
            &rerun::TextDocument::from_markdown(self.overlay.page.as_str()),
        );
        self.ok(r);
        self.log_graph_style(false);
        // The tree size and the steps to the goal every iteration (the
        // viewer's step interpolation showed values one change late when they
        // were logged only on change); the time per iteration as the mean of
        // every MS_WINDOW iterations (less noise, fewer rows).
        self.log_tree_size(ev.tree_size);
        if let Some(d) = ev.goal_distance {
            let r = self.rec.log(
                self.paths.goal_distance.clone(),
                &rerun::Scalars::single(d as f64),
            );
            self.ok(r);
        }
        self.ms.0 += ev.seconds * 1e3;
        self.ms.1 += 1;
        if self.ms.1 >= MS_WINDOW {
            self.log_ms();
        }
        // Both costs every iteration once they exist: step lines, not lone points.
        if let (Some(c), Some(path)) = (ev.best_cost, &self.best_cost_path) {
            let r = self.rec.log(path.clone(), &rerun::Scalars::single(c));
            self.ok(r);
        }
        self.log_plan_cost(ev.iteration);
        // Last: a checkpoint for this iteration means all of it is in the file.
        self.checkpoint(ev.iteration);
        self.flow()
    }

    fn tree_finished(&mut self, ev: &TreeFinished<'_>) -> Flow {
        self.at(ev.iteration);
        // The time series reaches the tree's last iteration (the tree size
        // is logged every iteration already).
        self.log_ms();
        // No flush of the growing tree's entities: they are cleared now, and
        // the finished trees' entity gets the tree (exact costs, from the tree the planner lends).
        self.clear_overlay();
        if let Some(t) = self.tree.take() {
            self.collapse_tree(&t, ev.tree);
        }
        let line = format!(
            "{} tree finished: {} iterations, {} nodes, {} goal(s)",
            ev.phase, ev.iterations, ev.nodes, ev.goals
        );
        self.log_text(rerun::TextLogLevel::INFO, &line);
        // The bookkeeping of a finished tree is no longer needed: the recording has it.
        self.tree = None;
        self.flow()
    }

    fn plan_improved(&mut self, iteration: u64, plan: &Plan) -> Flow {
        self.at(iteration);
        let r = self.rec.log(
            self.paths.plan_best.clone(),
            &rerun::LineStrips3D::new(plan_strips(plan, Layer::Plan))
                .with_colors([palette::PLAN_PREFIX, palette::PLAN_SUFFIX])
                .with_radii([rerun::Radius::new_ui_points(2.5)])
                .with_labels([
                    format!("best prefix (length {:.4})", plan.prefix_cost),
                    format!("best suffix (length {:.4})", plan.suffix_cost),
                ]),
        );
        self.ok(r);
        self.plan_cost = Some((plan.total, u64::MAX));
        self.log_plan_cost(iteration);
        let line = format!(
            "plan improved: total cost {:.4} (prefix {:.4}, suffix {:.4}, lambda {})",
            plan.total, plan.prefix_cost, plan.suffix_cost, plan.lambda
        );
        self.log_text(rerun::TextLogLevel::INFO, &line);
        self.flow()
    }

    fn finished(&mut self, iteration: u64, plan: Option<&Plan>) -> Flow {
        self.at(iteration);
        if self.finished_pending {
            self.log_finished();
        }
        self.clear_overlay();
        self.log_plan_cost(iteration);
        let outcome = match plan {
            Some(plan) => {
                // The final plan replaces the best one: drawn once, thick, on top.
                let r = self
                    .rec
                    .log(self.paths.plan_best.clone(), &rerun::Clear::flat());
                self.ok(r);
                let r = self.rec.log(
                    self.paths.plan_final.clone(),
                    &rerun::LineStrips3D::new(plan_strips(plan, Layer::FinalPlan))
                        .with_colors([palette::PLAN_PREFIX, palette::PLAN_SUFFIX])
                        .with_radii([rerun::Radius::new_ui_points(4.0)])
                        .with_labels([
                            format!("final prefix (length {:.4})", plan.prefix_cost),
                            format!("final suffix (length {:.4})", plan.suffix_cost),
                        ])
                        .with_show_labels(true),
                );
                self.ok(r);
                let line = format!("finished: plan of total cost {:.4}", plan.total);
                self.log_text(rerun::TextLogLevel::INFO, &line);
                RunOutcome::Planned(RecordedPlan::of(plan))
            }
            None => {
                self.log_text(rerun::TextLogLevel::WARN, "finished without a plan");
                RunOutcome::Failed
            }
        };
        let r = self.rec.log(
            self.paths.phase.clone(),
            &rerun::StateChange::single("finished"),
        );
        self.ok(r);
        let r = metadata::log_run_result(&self.rec, &self.spec.strategy, iteration, &outcome);
        self.ok(r);
        if let Err(e) = self.rec.flush_async() {
            self.report(e);
        }
        self.flow()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_is_normalized() {
        let l = TreeLayout {
            bucket_size: 100,
            tail_size: 8,
            exact_costs: true,
        }
        .normalized();
        assert_eq!(l.bucket_size % l.tail_size, 0);
        assert_eq!(l.bucket_size, 96);
        let one = TreeLayout {
            bucket_size: 1,
            tail_size: 8,
            exact_costs: false,
        }
        .normalized();
        assert_eq!((one.bucket_size, one.tail_size), (1, 1));
        let big = TreeLayout {
            bucket_size: 4096,
            tail_size: 1,
            exact_costs: true,
        }
        .normalized();
        assert!(big.bucket_size / big.tail_size <= 64);
    }

    #[test]
    fn heat_colors_span_the_map() {
        assert_eq!(heat_color(0.0), [68, 1, 84]);
        assert_eq!(heat_color(1.0), [253, 231, 37]);
        assert_eq!(heat_color(f32::NAN), [68, 1, 84]);
    }
}
