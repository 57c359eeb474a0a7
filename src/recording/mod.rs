//! The Rerun visual debugger: a [`RerunRecorder`] is an [`Observer`](crate::planner::Observer)
//! that logs a planner run into a Rerun recording, a [`Recording`] is the
//! recording itself (a file, a live viewer, or both), and [`read_metadata`]
//! reads back what a recording needs to be a bug report on its own.
//! `nngtl plan` and `nngtl compare` run the recorder in a
//! [`Background`](crate::planner::Background): on a thread of its own,
//! beside the planner, seeing the same events and trees (the recording's
//! content is the same either way).
//!
//! # Entity layout
//!
//! Everything a strategy logs lives in one subtree named after it (`<S>` below:
//! `uniform`, `biased`, `nn`), so that `nngtl compare` puts several strategies in
//! one recording. Spatial entities live under a `world` entity whose transform
//! scales the workspace so that its larger side is 1: positions are logged in
//! workspace coordinates (x, y) and on a layer (z, `scene::Layer`: guidance heatmap,
//! finished trees, workspace, tree, goals, the iteration's lines and markers,
//! plans, start, bottom to top). The workspace views are 3D views looking
//! straight down (`blueprint`): the viewer gives 2D drawings a depth offset
//! per entity, which shifts them on WebGL, and 3D drawings none.
//!
//! | entity | archetypes | when |
//! |---|---|---|
//! | `world`, `<S>/world` | `Transform3D` (the workspace's larger side 1); `<S>/world` also `AnnotationContext` (state id -> name, colour) | static |
//! | `world/workspace/{bounds,obstacles,regions,region_labels,start,start/label}` | `LineStrips3D` (obstacles hatched), `Points3D` (labels) | static |
//! | `task/{description,formula,scenario}` | `TextDocument` (Markdown; the description links to entities with `recording://`) | static |
//! | `meta/recording`, `meta/runs/<S>`, `meta/runs/<S>/result` | `AnyValues`: scenario text, JSON, planner TOML, exact plan | static |
//! | `meta/runs/<S>/checkpoint` | `AnyValues` (`iteration`): the file holds everything up to here (the growing tree's rows not sent yet are later) | every [`FLUSH_SECONDS`] |
//! | `<S>/automaton` | `GraphNodes`, `GraphEdges` (each transition `q -> [guard] -> q'`) | static; the chosen states' sizes and colours, the guidance's state weights as colours, over time |
//! | `<S>/world/tree` | `AnyValues` (`phase`): which tree the growing tree's entities show | at each tree start |
//! | `<S>/world/tree/<k>` | `LineStrips3D`, one edge per node ending at it (`class_ids` = automaton state), `node`: one struct per node (`id`, `parent`, `cost`, `label`, dictionary-coded; the hover card shows it): the growing tree, one entity per cell of its quadtree, shared by every tree of the run (recordings made before the cells: `<b>` a bucket of 64 ids, and `tree/open/<j>`) | at the iterations that add or change one of their nodes, sent in chunks of a cell's rows; `Clear` when the tree finishes |
//! | `<S>/world/goals/<k>` | `Points3D` (the growing tree's goal nodes, with their costs) | on each goal; `Clear` when the tree finishes |
//! | `<S>/world/finished/tree/<k>` | the same for the `k`-th tree the run finished (plus `phase` in `node`), light grey (static colour), below the growing tree (recordings made before: every finished tree in `finished/tree`) | when the tree finishes; `Clear` when it resumes |
//! | `<S>/world/finished/goals` | `Points3D`: every finished tree's goals | once per iteration in which a tree finishes (or resumes) |
//! | `<S>/world/iteration/points` | `Points3D`: x_rand, x_nearest, x_new, q_closest, x^L, waypoint, and the labels moved off a crowded place (each on a tiny point of its own, `labels`) | every iteration (every iteration recorded, see [`RerunRecorder::recording_every`]; so below); `Clear` at the end of each tree and of the run |
//! | `<S>/world/iteration/lines` | `LineStrips3D`: sampling region (S-6 wedge, drawn within the workspace), steering, new edges, rewired edges (old dark red, new dark green, thick) | every iteration; `Clear` at the end of each tree and of the run |
//! | `<S>/world/plan/{best,final}` | `LineStrips3D` (prefix navy, suffix crimson; above the trees) | when the plan improves / at the end (`best` is then cleared: `final`, thicker, replaces it) |
//! | `<S>/world/guidance/heatmap` | `Mesh3D`: a rectangle on the workspace, the strategy's guidance heatmap as its texture (blended onto the background: meshes are drawn opaque) | when a strategy's guidance for a tree has a heatmap |
//! | `<S>/guidance/state_weights` | `BarChart`: the guidance's weight per automaton state (also the graph's state colours) | when a strategy's guidance for a tree has state weights |
//! | `<S>/<entity>` | `AnyValues`: a draw's numbers (`Decision::data`, e.g. `nn/sample`) | every iteration whose decision has data |
//! | `<S>/log` | `TextLog`: one headline per iteration (why the sample was drawn, what it added or why nothing) | every iteration, and on events |
//! | `<S>/log/debug` | `TextLog`: where and why a debugging session (`nngtl debug`) paused | at each pause (a point replayed from the seed: at its iteration) |
//! | `<S>/why` | `TextDocument` (Markdown): the iteration step by step, with numbers and meanings | every iteration |
//! | `<S>/phase` | `StateChange`: `prefix`, `suffix_0`, ..., `finished` | at each tree start |
//! | `<S>/stats/{tree_size,goal_distance}` | `Scalars` (+ static `SeriesLines`): the tree size, its fewest automaton steps to the goal | every iteration, and at each tree start |
//! | `<S>/stats/iteration_ms` | `Scalars` (+ static `SeriesLines`): mean milliseconds per iteration | every 10 iterations and at each tree's end |
//! | `<S>/stats/best_cost/<phase>` | `Scalars` (+ static `SeriesPoints`: markers, one series per tree) | every iteration once that tree has a goal |
//! | `<S>/stats/plan_cost` | `Scalars` (+ static `SeriesPoints`: markers): the best plan's cost | every iteration once there is a plan, and at the end |
//!
//! The blueprint ([`blueprint`]) is sent with the scene, so that it can frame
//! every workspace view on the workspace (see `blueprint::send`); a recording
//! that never logs a scene gets it at [`Recording::finish`].
//!
//! Every path is defined once, in [`paths`] (the writer, the reader, the
//! blueprint and the tests use it). `<phase>` (the `phase` values, and the
//! trees' names in the log and the documents) is `prefix` or `suffix_<k>`
//! ([`paths::phase_name`]). A workspace
//! view draws no 2D entity, and few entities whatever the number of trees
//! (see `recordings/README.md`, "Entities per view"). Every temporal entity is on the
//! sequence timeline [`TIMELINE`] (`iteration`, the planner's global counter);
//! no wall-clock timeline is logged.
//!
//! # The tree, at any iteration, in data that does not grow with the run
//!
//! The growing tree's nodes are grouped by place, in the leaves of a
//! quadtree over the workspace (at most [`TreeLayout::cell_size`] nodes a
//! leaf; a full leaf splits in four and hands its entity to its fullest
//! quarter); one entity per leaf holds its nodes: the edge to each node's
//! parent (the node is where it ends), automaton state as class id, node id,
//! parent, cost, label. At the end of each iteration, every leaf in which a
//! node was added or rewired gets a row, whole: the iteration's changes are
//! all near its sample, so that is one or two leaves whatever the number of
//! rewirings. Rerun's latest-at semantics then show, at any point of the
//! timeline, the tree as it was after that iteration. The recorder keeps each
//! leaf's rows as the records that changed and sends them as one chunk (up
//! to 256 rows, or once its oldest row is max(1024, 64 per leaf entity)
//! iterations old; at the tree's end they wait in an outbox for the next
//! trees' rows of the same entity, `tree_log::Outbox`): a chunk's fixed
//! cost (about 1 KB of file, and in the file sink about what 100 KB of rows
//! cost) is shared by many rows, rows of one leaf differ in a few nodes (which the
//! file's compression finds), and the bytes per iteration stay about the
//! same from short runs to long ones. The recorder's own memory is O(tree)
//! plus the changed records of the rows not sent yet. See
//! [`TreeLayout::exact_costs`] for the costs of a rewired node's descendants.
//!
//! # Files
//!
//! [`Recording::save`] writes `FILE.rrd.partial` and renames it to `FILE.rrd` in
//! [`Recording::finish`]. A run that is killed leaves `FILE.rrd.partial`: it
//! loads in the viewer and in [`read_metadata`] / [`reader::RecordingReader`],
//! without Rerun's footer; everything up to the last checkpoint
//! ([`RecordedRun::checkpoint`], logged every [`FLUSH_SECONDS`] for the
//! iteration up to which the growing tree's rows are sent: up to
//! max(1024, 64 per leaf entity) iterations before it) is there, and the
//! last flush after it may be cut short. A recording dropped without
//! [`Recording::finish`] (an error path) is finalized by Rerun but keeps its
//! `.partial` name.
//!
//! May import: `util`, `buchi`, `workspace`, `problem`, `tree`, `plan`, `nn`, `sampling`, `planner`; it knows strategies only as `Strategy` values and decisions only through `Decision::headline`, `details`, `sketch` and `data` (the README's code map; `tests/structure.rs` checks it).

mod batch;
mod blueprint;
mod columns;
mod guidance;
mod labels;
mod metadata;
pub mod narration;
mod overlay;
pub mod palette;
pub mod paths;
pub mod png;
pub mod reader;
mod recorder;
mod scene;
mod series;
mod tree_log;
mod writer;

pub use blueprint::blueprint;
pub use metadata::{RecordedPlan, RecordedRun, RecordingMetadata, RunOutcome, read_metadata};
pub use palette::state_color;
pub use recorder::{RecorderStats, RerunRecorder};
pub use scene::{SceneRef, exclusive_guard_text, guard_text};
pub use tree_log::TreeLayout;

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use thiserror::Error;

use crate::planner::Budget;

/// The name of the sequence timeline every temporal entity is logged on.
pub const TIMELINE: &str = "iteration";

/// The Rerun application id of nngtl recordings.
pub const APPLICATION_ID: &str = "nngtl";

/// The version of the rerun crate this build logs with; the viewer must match
/// (`pip install rerun-sdk==0.36.3`).
pub const RERUN_VERSION: &str = "0.36.3";

/// How often, at most, buffered data reaches the file (the batcher's flush
/// tick), and how often a file recording logs a checkpoint (the growing
/// tree's rows go out in chunks of a cell's rows, see [`TreeLayout`]).
pub const FLUSH_SECONDS: f64 = 2.0;

/// How long [`Recording::finish`] waits for the data to reach its sinks (a live
/// viewer that went away must not hang the end of a run).
pub const FINISH_TIMEOUT_SECONDS: u64 = 10;

/// The flush tick when streaming to a live viewer.
pub const LIVE_FLUSH_SECONDS: f64 = 0.05;

/// A live viewer to stream to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LiveViewer {
    /// A running viewer at this URL (default `rerun+http://127.0.0.1:9876/proxy`).
    Connect(Option<String>),
    /// Start one: the `rerun` binary on `PATH` (`pip install rerun-sdk==0.36.3`).
    Spawn,
}

/// What can go wrong while recording or reading a recording.
#[derive(Debug, Error)]
pub enum RecordingError {
    /// Neither a file nor a viewer was asked for.
    #[error("nothing to record to: give a file, a viewer, or both")]
    NoSink,
    /// The Rerun stream could not be created (file, viewer connection, spawn).
    #[error("cannot start the recording: {0}")]
    Stream(#[from] rerun::RecordingStreamError),
    /// Data could not be logged (a serialization failure).
    #[error("cannot log to the recording: {0}")]
    Log(String),
    /// The live viewer asked for does not answer (and there is no file).
    #[error("{0}")]
    Viewer(String),
    /// The data did not reach the sink.
    #[error("cannot flush the recording: {0}")]
    Flush(String),
    /// The finished file could not be moved into place.
    #[error("cannot move {from} to {to}: {source}")]
    Rename {
        /// The temporary file.
        from: PathBuf,
        /// The final name.
        to: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file could not be opened or read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The recording.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a readable Rerun recording.
    #[error("{path}: not a readable Rerun recording: {message}")]
    Decode {
        /// The recording.
        path: PathBuf,
        /// The decoder's message.
        message: String,
    },
    /// The recording holds no nngtl metadata.
    #[error(
        "{path}: no nngtl metadata in this recording (nngtl writes it into every recording it makes)"
    )]
    NoMetadata {
        /// The recording.
        path: PathBuf,
    },
    /// The embedded metadata does not parse.
    #[error("{path}: bad nngtl metadata: {message}")]
    BadMetadata {
        /// The recording.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// What a recording says about itself before any run: the scenario file, the
/// strategies it will hold, the version and the model files.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingHeader {
    /// The scenario file's text, verbatim.
    pub scenario_source: String,
    /// Where the scenario was read from, for the record (not needed to reproduce).
    pub scenario_path: Option<String>,
    /// The scenario's name.
    pub scenario_name: String,
    /// The strategies the recording will hold (their samplers' names), in
    /// the blueprint's order.
    pub strategies: Vec<String>,
    /// `(file name, sha256)` of each model file used (NN strategy).
    pub model_hashes: Vec<(String, String)>,
    /// The instruction set tract's kernels used for those models
    /// (`nn::kernels::kernels`), where models were used: another machine's
    /// kernels may give nn runs that differ in rare draws.
    pub kernels: Option<String>,
    /// The automaton file's text (HOA) when the run used `--automaton` instead
    /// of translating the formula.
    pub automaton_source: Option<String>,
    /// The occupancy map the scenario was traced from (`[workspace] map`),
    /// drawn under the workspace as RViz draws a map; without one the
    /// obstacles are hatched.
    pub map: Option<std::sync::Arc<crate::workspace::occupancy::OccupancyMap>>,
    /// Whether a live viewer's time panel follows the newest iteration (a
    /// debugging session, `nngtl debug`) rather than opening paused. Not
    /// stored in the recording.
    pub follow_live: bool,
}

impl RecordingHeader {
    /// A header for a scenario file's text and the strategies to record.
    pub fn new(
        scenario_name: impl Into<String>,
        scenario_source: impl Into<String>,
        strategies: impl IntoIterator<Item = impl AsRef<str>>,
    ) -> RecordingHeader {
        RecordingHeader {
            scenario_source: scenario_source.into(),
            scenario_path: None,
            scenario_name: scenario_name.into(),
            strategies: strategies
                .into_iter()
                .map(|s| s.as_ref().to_string())
                .collect(),
            model_hashes: Vec::new(),
            kernels: None,
            automaton_source: None,
            map: None,
            follow_live: false,
        }
    }

    /// With [`RecordingHeader::follow_live`] set to `live`.
    pub fn following(mut self, live: bool) -> RecordingHeader {
        self.follow_live = live;
        self
    }
}

/// How one run was started: what `nngtl reproduce` needs besides the
/// scenario (stored as JSON in the recording: `meta/runs/<S>`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunSpec {
    /// The strategy: its sampler's name ([`crate::sampling::Sampler::name`];
    /// `nngtl reproduce` knows the names of [`crate::sampling::Strategy`]),
    /// which is the run's entity subtree.
    pub strategy: String,
    /// The seed.
    pub seed: u64,
    /// The budget the planner ran with.
    pub budget: Budget,
    /// The command line that started the run, for the record.
    pub command_line: Option<String>,
    /// The strategy's resolved settings (its `[sampler.TABLE]`, defaults
    /// filled in), which `nngtl reproduce` plans with; absent in recordings
    /// made before strategies had tables of their own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settings: Option<toml::Table>,
}

/// Where the data goes.
#[derive(Debug)]
enum Target {
    /// A file being written under a temporary name.
    File { partial: PathBuf, path: PathBuf },
    /// A live viewer, a memory buffer, or a stream set up by the caller.
    Stream,
}

/// State shared between a [`Recording`] and its recorders.
#[derive(Debug)]
pub(crate) struct Shared {
    /// The recording's header.
    pub header: RecordingHeader,
    /// Whether the shared scene (workspace, task) has been logged.
    pub scene_logged: std::sync::atomic::AtomicBool,
    /// Whether the blueprint has been sent (with the scene, or at the end).
    pub blueprint_sent: std::sync::atomic::AtomicBool,
    /// The first logging error, reported by [`Recording::finish`].
    pub first_error: Mutex<Option<String>>,
    /// Whether `first_error` is set (read on every event).
    pub failed: std::sync::atomic::AtomicBool,
    /// Whether a live viewer is among the sinks: the growing tree's rows
    /// then go out on the wall clock, not in windows of iterations.
    pub live: bool,
}

impl Shared {
    /// Sends the blueprint once: framed on the workspace when its extent is
    /// known (with the scene), else (a recording without a scene) plain.
    pub(crate) fn send_blueprint_once(
        &self,
        rec: &rerun::RecordingStream,
        extent: Option<&blueprint::Extent>,
    ) {
        if self
            .blueprint_sent
            .swap(true, std::sync::atomic::Ordering::SeqCst)
        {
            return;
        }
        let strategies: Vec<&str> = self.header.strategies.iter().map(String::as_str).collect();
        let follow = self.header.follow_live;
        if let Err(e) = blueprint::send(rec, &strategies, extent, follow) {
            self.report(e);
        }
    }

    pub(crate) fn report(&self, err: impl std::fmt::Display) {
        if let Ok(mut slot) = self.first_error.lock()
            && slot.is_none()
        {
            *slot = Some(err.to_string());
            self.failed.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    }

    /// The first logging error, if any (cheap when there is none).
    pub(crate) fn first_error(&self) -> Option<String> {
        if !self.failed.load(std::sync::atomic::Ordering::Relaxed) {
            return None;
        }
        self.first_error.lock().ok().and_then(|s| s.clone())
    }
}

/// A Rerun recording of one or more planner runs: a file, a live viewer, or a
/// caller-provided stream. Create recorders with [`Recording::recorder`], run
/// the planners, then call [`Recording::finish`].
#[derive(Debug)]
pub struct Recording {
    stream: rerun::RecordingStream,
    target: Target,
    shared: Arc<Shared>,
    /// Why the live viewer given to [`Recording::create`] was left out.
    live_unreachable: Option<String>,
}

/// How long [`Recording::create`] waits for a live viewer to accept a connection.
pub const CONNECT_PROBE_SECONDS: u64 = 2;

/// Whether something listens at the host and port of a `rerun+http(s)://`
/// URL: the gRPC client queues a bounded number of messages for a viewer it
/// cannot reach and then blocks the run, so an absent viewer is found out
/// before any data is sent to it.
fn probe_viewer(url: &str) -> Result<(), String> {
    use std::net::{TcpStream, ToSocketAddrs};
    let rest = url
        .split_once("://")
        .map_or(url, |(_, r)| r)
        .split('/')
        .next()
        .unwrap_or("");
    let addrs: Vec<_> = rest
        .to_socket_addrs()
        .map_err(|e| format!("no viewer at {url}: cannot resolve '{rest}': {e}"))?
        .collect();
    let timeout = std::time::Duration::from_secs(CONNECT_PROBE_SECONDS);
    for a in &addrs {
        if TcpStream::connect_timeout(a, timeout).is_ok() {
            return Ok(());
        }
    }
    Err(format!(
        "no viewer listening at {url} (start one with `rerun`, or use --spawn)"
    ))
}

/// The partial name a file recording is written under until it is finished.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// The chunk batcher's configuration: an entity's pending rows are flushed
/// on the timer, or when they reach [`BATCH_BYTES`] (so that what the batcher
/// holds does not grow with the iteration rate). Rerun then skips the next
/// timer tick for every entity, which could keep the quiet entities out of
/// the file for a long time; the recorders' checkpoints flush everything
/// every [`FLUSH_SECONDS`] whatever the batcher does, so what a killed run
/// loses is bounded by that plus what is in flight (at most
/// `max_bytes_in_flight`, beyond which logging waits for the writer).
fn batcher_config(tick_seconds: f64) -> rerun::log::ChunkBatcherConfig {
    rerun::log::ChunkBatcherConfig {
        flush_tick: std::time::Duration::from_secs_f64(tick_seconds),
        flush_num_bytes: BATCH_BYTES,
        flush_num_rows: u64::MAX,
        max_bytes_in_flight: 16 * 1024 * 1024,
        ..rerun::log::ChunkBatcherConfig::DEFAULT
    }
}

/// The most bytes of one entity's rows the batcher holds before it makes
/// them a chunk.
const BATCH_BYTES: u64 = 1024 * 1024;

/// Whether a recording file ends with its chunk index (Rerun's RRD footer:
/// a manifest of every chunk, which lets tools and viewers seek in the file).
/// The file sink keeps an entry per chunk in memory until the file is
/// finished, about 6.8 KB each (9,630 chunks for the 90,580 iterations of
/// `patrol.toml --refine 10000`), so for long runs the index is what grows;
/// without it the recorder's memory is bounded, and the file is still a
/// complete recording (`rerun rrd merge FILE -o OUT` writes a copy with it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FileIndex {
    /// End the file with its chunk index (the default).
    #[default]
    Write,
    /// Leave it out.
    Skip,
}

fn builder(header: &RecordingHeader, tick_seconds: f64) -> rerun::RecordingStreamBuilder {
    rerun::RecordingStreamBuilder::new(APPLICATION_ID)
        .recording_name(format!(
            "{} ({})",
            header.scenario_name,
            header.strategies.join(", ")
        ))
        .batcher_config(batcher_config(tick_seconds))
        // Explicitly enabled: a `RERUN=off` environment must not silently drop a requested file.
        .enabled(true)
}

impl Recording {
    /// Records to `path` (an `.rrd` file). The data goes to `path.partial` until
    /// [`Recording::finish`] renames it; an interrupted run leaves the partial file.
    pub fn save(
        path: impl AsRef<Path>,
        header: RecordingHeader,
    ) -> Result<Recording, RecordingError> {
        let path = path.as_ref().to_path_buf();
        let partial = partial_path(&path);
        let stream = builder(&header, FLUSH_SECONDS).save(&partial)?;
        Ok(Recording::with_target(
            stream,
            Target::File { partial, path },
            header,
            false,
        ))
    }

    /// Streams to a running viewer at `url` (default `rerun+http://127.0.0.1:9876/proxy`).
    pub fn connect(
        url: Option<&str>,
        header: RecordingHeader,
    ) -> Result<Recording, RecordingError> {
        let url = url.unwrap_or(rerun::DEFAULT_CONNECT_URL).to_string();
        probe_viewer(&url).map_err(RecordingError::Viewer)?;
        let stream = builder(&header, LIVE_FLUSH_SECONDS).connect_grpc_opts(url)?;
        Ok(Recording::with_target(stream, Target::Stream, header, true))
    }

    /// Spawns a viewer (the `rerun` binary on `PATH`, `pip install rerun-sdk==0.36.3`) and streams to it.
    pub fn spawn(header: RecordingHeader) -> Result<Recording, RecordingError> {
        let stream = builder(&header, LIVE_FLUSH_SECONDS).spawn()?;
        Ok(Recording::with_target(stream, Target::Stream, header, true))
    }

    /// Records to a file, a live viewer, or both at once (`--record FILE.rrd
    /// --connect`): the general form of [`Recording::save`], [`Recording::connect`]
    /// and [`Recording::spawn`].
    pub fn create(
        file: Option<&Path>,
        live: Option<&LiveViewer>,
        header: RecordingHeader,
    ) -> Result<Recording, RecordingError> {
        Recording::create_with(file, live, header, FileIndex::Write)
    }

    /// [`Recording::create`], choosing whether the file gets its chunk index
    /// (see [`FileIndex`]).
    pub fn create_with(
        file: Option<&Path>,
        live: Option<&LiveViewer>,
        header: RecordingHeader,
        index: FileIndex,
    ) -> Result<Recording, RecordingError> {
        let mut sinks: Vec<Box<dyn rerun::sink::LogSink>> = Vec::new();
        let mut live_unreachable = None;
        let target = match file {
            Some(path) => {
                let partial = partial_path(path);
                let options = rerun::sink::FileSinkOptions {
                    write_footer: index == FileIndex::Write,
                };
                let sink = rerun::sink::FileSink::with_options(&partial, options)
                    .map_err(rerun::RecordingStreamError::from)?;
                sinks.push(Box::new(sink));
                Target::File {
                    partial,
                    path: path.to_path_buf(),
                }
            }
            None => Target::Stream,
        };
        if let Some(live) = live {
            let url = match live {
                LiveViewer::Connect(url) => url
                    .clone()
                    .unwrap_or_else(|| rerun::DEFAULT_CONNECT_URL.to_string()),
                LiveViewer::Spawn => {
                    let info = rerun::spawn(&rerun::SpawnOptions::default())
                        .map_err(rerun::RecordingStreamError::from)?;
                    format!("rerun+http://127.0.0.1:{}/proxy", info.port)
                }
            };
            let uri: rerun::external::re_uri::ProxyUri =
                url.parse().map_err(rerun::RecordingStreamError::from)?;
            match probe_viewer(&url) {
                Ok(()) => sinks.push(Box::new(rerun::sink::GrpcSink::new(uri))),
                // Without a file there is nothing to record into.
                Err(why) if sinks.is_empty() => return Err(RecordingError::Viewer(why)),
                Err(why) => live_unreachable = Some(why),
            }
        }
        if sinks.is_empty() {
            return Err(RecordingError::NoSink);
        }
        let tick = if live.is_some() {
            LIVE_FLUSH_SECONDS
        } else {
            FLUSH_SECONDS
        };
        let stream = builder(&header, tick).set_sinks(sinks)?;
        let mut rec = Recording::with_target(stream, target, header, live.is_some());
        rec.live_unreachable = live_unreachable;
        Ok(rec)
    }

    /// Records into a stream the caller set up (memory sink, several sinks...).
    pub fn from_stream(stream: rerun::RecordingStream, header: RecordingHeader) -> Recording {
        Recording::with_target(stream, Target::Stream, header, false)
    }

    fn with_target(
        stream: rerun::RecordingStream,
        target: Target,
        header: RecordingHeader,
        live: bool,
    ) -> Recording {
        // Only the `iteration` timeline: no wall-clock column on every row
        // (bytes, and run-to-run differences in the logical content).
        stream.set_log_time_enabled(false);
        stream.set_log_tick_enabled(false);
        let rec = Recording {
            stream,
            target,
            shared: Arc::new(Shared {
                header,
                scene_logged: Default::default(),
                blueprint_sent: Default::default(),
                first_error: Default::default(),
                failed: Default::default(),
                live,
            }),
            live_unreachable: None,
        };
        rec.log_header();
        rec
    }

    /// Logs the header. The blueprint follows with the scene (it frames the
    /// workspace views on the workspace), or at [`Recording::finish`].
    fn log_header(&self) {
        let header = &self.shared.header;
        if let Err(e) = metadata::log_header(&self.stream, header) {
            self.shared.report(e);
        }
    }

    /// The underlying stream (e.g. to log more).
    pub fn stream(&self) -> &rerun::RecordingStream {
        &self.stream
    }

    /// The header this recording was created with.
    pub fn header(&self) -> &RecordingHeader {
        &self.shared.header
    }

    /// The file being written (`FILE.rrd.partial`) and its final name, for a file recording.
    pub fn paths(&self) -> Option<(&Path, &Path)> {
        match &self.target {
            Target::File { partial, path } => Some((partial, path)),
            Target::Stream => None,
        }
    }

    /// A recorder for one run, logging under the subtree `spec.strategy`.
    pub fn recorder(&self, spec: RunSpec) -> RerunRecorder {
        self.recorder_with_layout(spec, TreeLayout::default())
    }

    /// Like [`Recording::recorder`], with a chosen tree layout (benchmarks).
    pub fn recorder_with_layout(&self, spec: RunSpec, layout: TreeLayout) -> RerunRecorder {
        RerunRecorder::new(self.stream.clone(), spec, layout, Arc::clone(&self.shared))
    }

    /// Logs the shared scene (workspace, task, description) now, if no recorder has yet.
    /// Recorders do this on their own when the planner hands them the problem.
    pub fn log_scene(&self, scene: &SceneRef<'_>) {
        scene::log_shared_once(&self.stream, &self.shared, scene, &self.shared.header);
    }

    /// Flushes everything, finalizes the file and, for a file recording, moves
    /// `FILE.rrd.partial` to `FILE.rrd`.
    ///
    /// A live viewer that cannot take the data within [`FINISH_TIMEOUT_SECONDS`]
    /// does not stop the file from being finished: that is reported in
    /// [`Finished::live_error`]. Errors are for the file (rename) and for data
    /// that could not be logged at all.
    ///
    /// Drop the recorders (or let the planners go) before calling this: data
    /// logged through them afterwards is not written.
    pub fn finish(self) -> Result<Finished, RecordingError> {
        // A recording that never saw a scene still gets its layout.
        self.shared.send_blueprint_once(&self.stream, None);
        // Bounded: a live viewer that went away must not hang the end of a run.
        let flushed = self
            .stream
            .flush_with_timeout(std::time::Duration::from_secs(FINISH_TIMEOUT_SECONDS));
        // Drains the batcher into the file and writes its footer, whatever the viewer does.
        self.stream.finalize_deferred_sinks();
        let path = match &self.target {
            Target::File { partial, path } => {
                std::fs::rename(partial, path).map_err(|source| RecordingError::Rename {
                    from: partial.clone(),
                    to: path.clone(),
                    source,
                })?;
                Some(path.clone())
            }
            Target::Stream => None,
        };
        let live_error = self
            .live_unreachable
            .clone()
            .or_else(|| flushed.err().map(|e| e.to_string()));
        if path.is_none()
            && let Some(e) = &live_error
        {
            return Err(RecordingError::Flush(e.clone()));
        }
        // A logging error leaves the rest of the recording valid: the file is
        // kept under its final name, and the error is reported.
        if let Ok(mut slot) = self.shared.first_error.lock()
            && let Some(msg) = slot.take()
        {
            return Err(RecordingError::Log(msg));
        }
        Ok(Finished { path, live_error })
    }
}

/// What [`Recording::finish`] did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Finished {
    /// The finished file (`FILE.rrd`), for a file recording.
    pub path: Option<PathBuf>,
    /// Why a live viewer may not have received everything (file recordings
    /// with a live viewer only; the file is complete regardless).
    pub live_error: Option<String>,
}
