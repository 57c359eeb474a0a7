//! What makes a recording a bug report on its own: the scenario file, the
//! strategy, seed, budget and parameters of each run, the versions, the model
//! hashes, and each run's final plan, embedded as static entities under `meta/`;
//! and [`read_metadata`], which decodes an `.rrd` and gets them back.
//!
//! Floating-point values that a reproduction depends on are stored exactly:
//! the planner parameters as TOML text (shortest round-trip decimal), the plan
//! as `Float64` arrays.

use std::io::BufReader;
use std::path::Path;
use std::sync::Arc;

use rerun::external::arrow::array::{
    Array, ArrayRef, Float64Array, StringArray, UInt32Array, UInt64Array,
};
use rerun::log::{Chunk, LogMsg};
use rerun::{ComponentDescriptor, RecordingStream, SerializedComponentBatch, StoreKind};
use serde::{Deserialize, Serialize};

use super::paths::{self, Entities};
use super::{RERUN_VERSION, RecordingError, RecordingHeader, RunSpec};
use crate::plan::{Plan, StopReason};
use crate::planner::Budget;
use crate::problem::PlannerConfig;
use crate::workspace::Point;

const JSON: &str = "nngtl.json";
const SCENARIO: &str = "scenario_source";
const PLANNER: &str = "planner_toml";
const OUTCOME: &str = "outcome";
const FINAL_ITERATION: &str = "final_iteration";
const STOPPED: &str = "stopped";
const PREFIX_XY: &str = "prefix_xy";
const SUFFIX_XY: &str = "suffix_xy";
const PREFIX_STATES: &str = "prefix_states";
const SUFFIX_STATES: &str = "suffix_states";
const COSTS: &str = "costs";

/// A plan as recorded, with exact coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedPlan {
    /// Prefix waypoints.
    pub prefix: Vec<[f64; 2]>,
    /// Suffix waypoints.
    pub suffix: Vec<[f64; 2]>,
    /// Automaton state at each prefix waypoint.
    pub prefix_states: Vec<usize>,
    /// Automaton state at each suffix waypoint.
    pub suffix_states: Vec<usize>,
    /// Prefix length.
    pub prefix_cost: f64,
    /// Suffix length.
    pub suffix_cost: f64,
    /// Prefix weight.
    pub lambda: f64,
    /// Weighted total.
    pub total: f64,
}

impl RecordedPlan {
    /// The record of a plan.
    pub fn of(plan: &Plan) -> RecordedPlan {
        let xy = |p: &Point| [p.x, p.y];
        RecordedPlan {
            prefix: plan.prefix.iter().map(xy).collect(),
            suffix: plan.suffix.iter().map(xy).collect(),
            prefix_states: plan.prefix_states.clone(),
            suffix_states: plan.suffix_states.clone(),
            prefix_cost: plan.prefix_cost,
            suffix_cost: plan.suffix_cost,
            lambda: plan.lambda,
            total: plan.total,
        }
    }

    /// The plan again.
    pub fn to_plan(&self) -> Plan {
        let pt = |p: &[f64; 2]| Point::new(p[0], p[1]);
        Plan {
            prefix: self.prefix.iter().map(pt).collect(),
            prefix_states: self.prefix_states.clone(),
            suffix: self.suffix.iter().map(pt).collect(),
            suffix_states: self.suffix_states.clone(),
            prefix_cost: self.prefix_cost,
            suffix_cost: self.suffix_cost,
            lambda: self.lambda,
            total: self.total,
        }
    }

    /// Whether `plan` is this plan, bit for bit.
    pub fn same_as(&self, plan: &Plan) -> bool {
        *self == RecordedPlan::of(plan)
    }
}

/// How a run ended, as recorded.
#[derive(Clone, Debug, PartialEq)]
pub enum RunOutcome {
    /// A plan was found.
    Planned(RecordedPlan),
    /// Planning ended without a plan.
    Failed,
}

/// One run in a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedRun {
    /// The strategy's name (the run's entity subtree; see [`super::RunSpec::strategy`]).
    pub strategy: String,
    /// The seed.
    pub seed: u64,
    /// The budget.
    pub budget: Budget,
    /// The planner's parameters.
    pub config: PlannerConfig,
    /// The command line that started it, if recorded.
    pub command_line: Option<String>,
    /// The strategy's resolved settings, when the recording has them
    /// (recordings made before `[sampler.*]` tables have their `[planner]`
    /// table's keys instead: [`PlannerConfig::moved`]).
    pub settings: Option<toml::Table>,
    /// How it ended; `None` when the recording stops before the end (an interrupted run).
    pub outcome: Option<RunOutcome>,
    /// The global iteration counter at the end, when it ended.
    pub final_iteration: Option<u64>,
    /// Why it stopped before the planner was done with it (a budget, a
    /// cap, a stop asked for), when it ended so.
    pub stopped: Option<StopReason>,
    /// The last iteration up to which the file is known to hold everything
    /// (checkpoints are written about every [`super::FLUSH_SECONDS`]); for an
    /// interrupted run, the iteration to look at.
    pub checkpoint: Option<u64>,
}

impl RecordedRun {
    /// The final plan, if the run ended with one.
    pub fn final_plan(&self) -> Option<&RecordedPlan> {
        match &self.outcome {
            Some(RunOutcome::Planned(p)) => Some(p),
            _ => None,
        }
    }
}

/// Everything a recording holds about how it was made.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingMetadata {
    /// The nngtl version that wrote it.
    pub nngtl_version: String,
    /// The rerun crate version it was written with.
    pub rerun_version: String,
    /// The scenario's name.
    pub scenario_name: String,
    /// The scenario file's text, verbatim.
    pub scenario_source: String,
    /// Where the scenario was read from.
    pub scenario_path: Option<String>,
    /// The strategies the recording was made for.
    pub strategies: Vec<String>,
    /// `(model file, sha256)` pairs.
    pub model_hashes: Vec<(String, String)>,
    /// The instruction set tract's kernels used for the models, where
    /// models were used (recordings before it: `None`).
    pub kernels: Option<String>,
    /// The automaton file (HOA) the runs used instead of translating the formula, if any.
    pub automaton_source: Option<String>,
    /// The runs, in the order of `strategies` (runs that never started are absent).
    pub runs: Vec<RecordedRun>,
    /// Whether the file ends with Rerun's footer (a finished recording) rather
    /// than being cut short (an interrupted run's `.rrd.partial`).
    pub complete: bool,
}

impl RecordingMetadata {
    /// The run of a strategy (by name, or a [`crate::sampling::Strategy`]).
    pub fn run(&self, strategy: impl AsRef<str>) -> Option<&RecordedRun> {
        let name = strategy.as_ref();
        self.runs.iter().find(|r| r.strategy == name)
    }
}

#[derive(Serialize, Deserialize)]
struct HeaderJson {
    nngtl_version: String,
    rerun_version: String,
    scenario_name: String,
    scenario_path: Option<String>,
    strategies: Vec<String>,
    model_hashes: Vec<(String, String)>,
    #[serde(default)]
    kernels: Option<String>,
    #[serde(default)]
    automaton_source: Option<String>,
}

fn utf8(field: &'static str, value: &str) -> SerializedComponentBatch {
    SerializedComponentBatch::new(
        Arc::new(StringArray::from(vec![value])),
        ComponentDescriptor::partial(field),
    )
}

fn f64s(field: &'static str, values: impl IntoIterator<Item = f64>) -> SerializedComponentBatch {
    SerializedComponentBatch::new(
        Arc::new(Float64Array::from_iter_values(values)),
        ComponentDescriptor::partial(field),
    )
}

fn u32s(field: &'static str, values: impl IntoIterator<Item = u32>) -> SerializedComponentBatch {
    SerializedComponentBatch::new(
        Arc::new(UInt32Array::from_iter_values(values)),
        ComponentDescriptor::partial(field),
    )
}

fn json<T: Serialize>(v: &T) -> Result<String, rerun::RecordingStreamError> {
    serde_json::to_string_pretty(v).map_err(|e| {
        rerun::RecordingStreamError::Chunk(rerun::log::ChunkError::Malformed {
            reason: format!("metadata: {e}"),
        })
    })
}

pub(crate) fn log_header(
    rec: &RecordingStream,
    header: &RecordingHeader,
) -> Result<(), rerun::RecordingStreamError> {
    let h = HeaderJson {
        nngtl_version: env!("CARGO_PKG_VERSION").to_string(),
        rerun_version: RERUN_VERSION.to_string(),
        scenario_name: header.scenario_name.clone(),
        scenario_path: header.scenario_path.clone(),
        strategies: header.strategies.clone(),
        model_hashes: header.model_hashes.clone(),
        kernels: header.kernels.clone(),
        automaton_source: header.automaton_source.clone(),
    };
    rec.log_serialized_batches(
        paths::META_RECORDING,
        true,
        [
            utf8(JSON, &json(&h)?),
            utf8(SCENARIO, &header.scenario_source),
        ],
    )?;
    // Also shown in the viewer's recording properties.
    rec.send_property(
        "nngtl",
        &rerun::AnyValues::default()
            .with_component_from_data(
                "version",
                Arc::new(StringArray::from(vec![env!("CARGO_PKG_VERSION")])),
            )
            .with_component_from_data(
                "scenario",
                Arc::new(StringArray::from(vec![header.scenario_name.as_str()])),
            )
            .with_component_from_data(
                "strategies",
                Arc::new(StringArray::from_iter_values(
                    header.strategies.iter().map(String::as_str),
                )),
            ),
    )?;
    Ok(())
}

pub(crate) fn log_run_spec(
    rec: &RecordingStream,
    spec: &RunSpec,
    config: &PlannerConfig,
) -> Result<(), rerun::RecordingStreamError> {
    let planner = toml::to_string(config).map_err(|e| {
        rerun::RecordingStreamError::Chunk(rerun::log::ChunkError::Malformed {
            reason: format!("metadata: {e}"),
        })
    })?;
    rec.log_serialized_batches(
        Entities::of(&spec.strategy).run,
        true,
        [utf8(JSON, &json(spec)?), utf8(PLANNER, &planner)],
    )
}

pub(crate) fn log_run_result(
    rec: &RecordingStream,
    strategy: &str,
    iteration: u64,
    outcome: &RunOutcome,
    stopped: Option<&StopReason>,
) -> Result<(), rerun::RecordingStreamError> {
    let path = Entities::of(strategy).result;
    let it = SerializedComponentBatch::new(
        Arc::new(UInt64Array::from(vec![iteration])),
        ComponentDescriptor::partial(FINAL_ITERATION),
    );
    let mut batches = vec![
        utf8(
            OUTCOME,
            match outcome {
                RunOutcome::Failed => "failed",
                RunOutcome::Planned(_) => "planned",
            },
        ),
        it,
    ];
    if let Some(reason) = stopped {
        batches.push(utf8(STOPPED, &json(reason)?));
    }
    if let RunOutcome::Planned(p) = outcome {
        batches.extend([
            f64s(PREFIX_XY, p.prefix.iter().flatten().copied()),
            f64s(SUFFIX_XY, p.suffix.iter().flatten().copied()),
            u32s(PREFIX_STATES, p.prefix_states.iter().map(|&q| q as u32)),
            u32s(SUFFIX_STATES, p.suffix_states.iter().map(|&q| q as u32)),
            f64s(COSTS, [p.prefix_cost, p.suffix_cost, p.lambda, p.total]),
        ]);
    }
    rec.log_serialized_batches(path, true, batches)
}

fn column<'a, T: 'static>(chunk: &'a Chunk, field: &'static str) -> Option<&'a T> {
    chunk
        .raw_component_array(field.into())
        .and_then(|a: &ArrayRef| a.as_any().downcast_ref::<T>())
}

fn string(chunk: &Chunk, field: &'static str) -> Option<String> {
    column::<StringArray>(chunk, field)
        .filter(|a| !a.is_empty() && a.is_valid(0))
        .map(|a| a.value(0).to_string())
}

fn floats(chunk: &Chunk, field: &'static str) -> Vec<f64> {
    column::<Float64Array>(chunk, field).map_or_else(Vec::new, |a| a.values().to_vec())
}

fn pairs(v: &[f64]) -> Vec<[f64; 2]> {
    v.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
}

fn states(chunk: &Chunk, field: &'static str) -> Vec<usize> {
    column::<UInt32Array>(chunk, field).map_or_else(Vec::new, |a| {
        a.values().iter().map(|&q| q as usize).collect()
    })
}

#[derive(Default)]
struct Found {
    header: Option<(HeaderJson, String)>,
    runs: Vec<(RunSpec, PlannerConfig)>,
    results: Vec<(String, u64, RunOutcome, Option<StopReason>)>,
    checkpoints: Vec<(String, u64)>,
}

fn bad(path: &Path, message: impl Into<String>) -> RecordingError {
    RecordingError::BadMetadata {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn visit(chunk: &Chunk, found: &mut Found, path: &Path) -> Result<(), RecordingError> {
    let entity = chunk.entity_path().to_string();
    let entity = entity.trim_start_matches('/');
    if entity == paths::META_RECORDING {
        if let (Some(j), Some(src)) = (string(chunk, JSON), string(chunk, SCENARIO)) {
            let h: HeaderJson = serde_json::from_str(&j).map_err(|e| bad(path, e.to_string()))?;
            found.header = Some((h, src));
        }
    } else if let Some(rest) = entity
        .strip_prefix(paths::META_RUNS)
        .and_then(|r| r.strip_prefix('/'))
    {
        let strategy_of = |name: &str| -> Result<String, RecordingError> {
            if name.is_empty() || name.contains('/') {
                return Err(bad(path, format!("{entity}: no strategy name")));
            }
            Ok(name.to_string())
        };
        if let Some(strategy) = rest.strip_suffix("/checkpoint") {
            if let Some(a) = column::<UInt64Array>(chunk, "iteration")
                && let Some(max) = a.values().iter().copied().max()
            {
                found.checkpoints.push((strategy_of(strategy)?, max));
            }
        } else if let Some(strategy) = rest.strip_suffix("/result") {
            let Some(outcome) = string(chunk, OUTCOME) else {
                return Ok(());
            };
            let iteration = column::<UInt64Array>(chunk, FINAL_ITERATION)
                .filter(|a| !a.is_empty())
                .map_or(0, |a| a.value(0));
            let outcome = match outcome.as_str() {
                "planned" => {
                    let costs = floats(chunk, COSTS);
                    if costs.len() != 4 {
                        return Err(bad(
                            path,
                            format!("{entity}: costs has {} values, not 4", costs.len()),
                        ));
                    }
                    RunOutcome::Planned(RecordedPlan {
                        prefix: pairs(&floats(chunk, PREFIX_XY)),
                        suffix: pairs(&floats(chunk, SUFFIX_XY)),
                        prefix_states: states(chunk, PREFIX_STATES),
                        suffix_states: states(chunk, SUFFIX_STATES),
                        prefix_cost: costs[0],
                        suffix_cost: costs[1],
                        lambda: costs[2],
                        total: costs[3],
                    })
                }
                "failed" => RunOutcome::Failed,
                other => return Err(bad(path, format!("{entity}: unknown outcome '{other}'"))),
            };
            let stopped = match string(chunk, STOPPED) {
                Some(j) => Some(
                    serde_json::from_str(&j)
                        .map_err(|e| bad(path, format!("{entity}: stopped: {e}")))?,
                ),
                None => None,
            };
            found
                .results
                .push((strategy_of(strategy)?, iteration, outcome, stopped));
        } else if let (Some(j), Some(planner)) = (string(chunk, JSON), string(chunk, PLANNER)) {
            let run: RunSpec = serde_json::from_str(&j).map_err(|e| bad(path, e.to_string()))?;
            let config: PlannerConfig =
                toml::from_str(&planner).map_err(|e| bad(path, format!("{entity}: {e}")))?;
            found.runs.push((run, config));
        }
    }
    Ok(())
}

/// Decodes the recording at `path` (a finished `.rrd` or an interrupted
/// `.rrd.partial`) through Rerun's decoder and returns what it embeds: the
/// scenario text, the strategies, seeds, budgets and parameters, the versions,
/// the model hashes and each run's final plan.
pub fn read_metadata(path: impl AsRef<Path>) -> Result<RecordingMetadata, RecordingError> {
    let path = path.as_ref();
    let file = std::fs::File::open(path).map_err(|source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut decoder =
        rerun::external::re_log_encoding::DecoderApp::decode_lazy(BufReader::new(file));
    let mut found = Found::default();
    let mut truncated = false;
    for (messages, msg) in decoder.by_ref().enumerate() {
        let msg = match msg {
            Ok(m) => m,
            // A run killed mid-write cuts the last message short: keep what came before.
            Err(_) if messages > 0 => {
                truncated = true;
                break;
            }
            Err(e) => {
                return Err(RecordingError::Decode {
                    path: path.to_path_buf(),
                    message: e.to_string(),
                });
            }
        };
        let LogMsg::ArrowMsg(store, arrow) = &msg else {
            continue;
        };
        if store.kind() != StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(arrow).map_err(|e| RecordingError::Decode {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        visit(&chunk, &mut found, path)?;
    }
    let complete = !truncated && decoder.rrd_manifests().is_ok_and(|m| !m.is_empty());
    let Some((h, scenario_source)) = found.header else {
        return Err(RecordingError::NoMetadata {
            path: path.to_path_buf(),
        });
    };
    let mut runs: Vec<RecordedRun> = found
        .runs
        .into_iter()
        .map(|(r, config)| RecordedRun {
            strategy: r.strategy,
            seed: r.seed,
            budget: r.budget,
            config,
            command_line: r.command_line,
            settings: r.settings,
            outcome: None,
            final_iteration: None,
            stopped: None,
            checkpoint: None,
        })
        .collect();
    for (strategy, it) in found.checkpoints {
        if let Some(run) = runs.iter_mut().find(|r| r.strategy == strategy) {
            run.checkpoint = Some(run.checkpoint.map_or(it, |c| c.max(it)));
        }
    }
    for (strategy, iteration, outcome, stopped) in found.results {
        if let Some(run) = runs.iter_mut().find(|r| r.strategy == strategy) {
            run.outcome = Some(outcome);
            run.final_iteration = Some(iteration);
            run.stopped = stopped;
        }
    }
    let order = |s: &str| {
        h.strategies
            .iter()
            .position(|x| x == s)
            .unwrap_or(usize::MAX)
    };
    runs.sort_by_key(|r| order(&r.strategy));
    Ok(RecordingMetadata {
        nngtl_version: h.nngtl_version,
        rerun_version: h.rerun_version,
        scenario_name: h.scenario_name,
        scenario_source,
        scenario_path: h.scenario_path,
        strategies: h.strategies,
        model_hashes: h.model_hashes,
        kernels: h.kernels,
        automaton_source: h.automaton_source,
        runs,
        complete,
    })
}
