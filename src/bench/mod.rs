//! `nngtl bench`: the paper's Table I on generated instances, against each
//! instance's optimum, on one machine or spread over a cluster.
//!
//! A benchmark is a list of jobs (instance x strategy x repeat, plus the
//! anytime runs), each a pure function of its settings: instance `k` of seed
//! `S` is drawn from [`instance_seed`]`(S, k, 0)` (the data set's derivation,
//! so a training instance is recognised by its seed, see [`check_unseen`]),
//! repeat `r` plans with seed `S + r`. Jobs run in parallel (rayon) and land in
//! a fixed order, so the rows do not depend on the thread count, and
//! `--shard i/N` (instances `k` with `k % N == i - 1`) followed by
//! [`merge`] gives the unsharded rows. Everything the summary holds is
//! computed from the rows ([`report`]).
//!
//! May import: `util`, `ltl`, `buchi`, `workspace`, `problem`, `tree`, `plan`, `check`, `optimum`, `generate`, `nn`, `sampling`, `planner`; never `recording` (the README's code map; `tests/structure.rs` checks it).

pub mod csv;
pub mod maps;
pub mod ompl;
pub mod plot;
pub mod report;
pub mod timing;

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Duration;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use report::{Center, Report, Summary, TaskClass, summarize};
pub use timing::{
    CYCLE_SCENARIO, GOALS_SCENARIO, IterationTimer, STATES_SCENARIO, WALLED_SCENARIO, Workload,
    time_per_iteration,
};

use crate::generate::{self, instance_seed};
use crate::nn::{ModelSource, Models};
use crate::plan::PlanFile;
use crate::planner::observer::{CONTINUE, Flow, IterationDone};
use crate::planner::{
    Budget, NoopObserver, Observer, PlanError, Planner, Stop, StopReason, Termination,
};
use crate::problem::Scenario;
use crate::problem::config::Neighbours;
use crate::problem::problem_of;
use crate::sampling::Strategy;
use crate::sampling::{Assignment, Registry, apply_all};
use crate::tree::Phase;
use crate::util::{Slice, write_atomic};
use crate::workspace::GuideMode;

/// The format tag of `bench.json`.
pub const FORMAT: &str = "nngtl-bench-1";

/// The file in a models directory that lists the seeds of the instances the
/// models were trained on (one per line).
pub use crate::nn::TRAINING_SEEDS_FILE;

/// What can go wrong in a benchmark.
#[derive(Debug, Error)]
pub enum BenchError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A CSV file is broken.
    #[error("{path}: line {line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// Line, from 1.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A benchmark directory does not fit the others (merge) or is broken.
    #[error("{path}: {message}")]
    Dir {
        /// The directory or file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The options make no benchmark.
    #[error("{0}")]
    Options(String),
    /// No generated scenario has an optimum as long as asked.
    #[error(
        "instance {index} of seed {seed}: no scenario with an optimal prefix of at least {min_optimum} in {attempts} attempts"
    )]
    NoInstance {
        /// The instance's index.
        index: usize,
        /// The benchmark seed.
        seed: u64,
        /// The optimal prefix length asked for.
        min_optimum: f64,
        /// Scenarios generated.
        attempts: usize,
    },
    /// An instance is one the models were trained on.
    #[error(
        "instance {index} of seed {seed} (instance seed {instance_seed}) is in the training set of {models}: the benchmark must use unseen instances"
    )]
    TrainingInstance {
        /// Its index.
        index: usize,
        /// The benchmark seed.
        seed: u64,
        /// The instance's seed.
        instance_seed: u64,
        /// The training seeds file.
        models: PathBuf,
    },
    /// The generator failed.
    #[error(transparent)]
    Generate(#[from] generate::GenerateError),
}

/// What a benchmark runs: `bench.json`'s parameters, equal in every shard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchParams {
    /// Generated instances.
    pub instances: usize,
    /// Seed of the instances and of the planners.
    pub seed: u64,
    /// Strategies, in the order of the rows.
    pub strategies: Vec<Strategy>,
    /// Planner seeds per instance and strategy.
    pub repeats: usize,
    /// Iteration budget of each tree.
    pub max_iterations: u64,
    /// Wall-clock cap of one run; a run it stops says so (`stop = time-cap`).
    pub time_cap_seconds: f64,
    /// Uniform iterations that still make an instance simple.
    pub simple_threshold: u64,
    /// The shortest optimal prefix an instance may have (`nngtl dataset --min-prefix`).
    pub min_optimum: f64,
    /// Instances (the first ones) with an anytime run.
    pub anytime_instances: usize,
    /// Prefix iterations of each anytime run.
    pub anytime_iterations: u64,
    /// `(file, sha256)` of the models, when a strategy uses them.
    pub models: Vec<(String, String)>,
    /// `[planner] p_region` for every run (0: the paper's algorithm).
    #[serde(default)]
    pub p_region: f64,
    /// `[planner] heat_power` for every run (1: the paper's algorithm).
    #[serde(default = "one")]
    pub heat_power: f64,
    /// `[planner] neighbours` for every run (radius: the paper's algorithm).
    #[serde(default, skip_serializing_if = "Neighbours::is_radius")]
    pub neighbours: Neighbours,
    /// `[sampler.*] guide` for every run (auto: the default).
    #[serde(default, skip_serializing_if = "GuideMode::is_default")]
    pub guide: GuideMode,
    /// `--set TARGET.KEY=VALUE` for every run, in order, after the three
    /// deprecated flags above (`--p-region`, `--heat-power`, `--guide`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub set: Vec<Assignment>,
}

impl BenchParams {
    /// Every setting the benchmark makes in each run's scenario: the
    /// deprecated flags' (where not at their defaults) as the tables they
    /// moved to, then `--set`'s.
    pub fn assignments(&self) -> Vec<Assignment> {
        let mut out: Vec<Assignment> = crate::sampling::deprecated_flags(
            (self.p_region != 0.0).then_some(self.p_region),
            (self.heat_power != 1.0).then_some(self.heat_power),
            (!self.guide.is_default()).then_some(self.guide),
        )
        .into_iter()
        .flat_map(|(_, sets)| sets)
        .collect();
        out.extend(self.set.iter().cloned());
        out
    }

    /// `scenario` as every run of the benchmark plans it: `neighbours` and
    /// [`BenchParams::assignments`] set (the runs and the anytime runs
    /// alike); what is wrong with a setting, naming it.
    pub fn configure(&self, scenario: &Scenario) -> Result<Scenario, String> {
        let mut s = scenario.clone();
        s.planner.neighbours = self.neighbours;
        apply_all(&self.assignments(), &mut s, &Registry::current())?;
        Ok(s)
    }
}

/// `heat_power`'s default in files written before it existed.
fn one() -> f64 {
    1.0
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopKind {
    /// A plan was found.
    Found,
    /// A tree used up its iteration budget.
    Budget,
    /// The time cap stopped it.
    TimeCap,
    /// The cap on the run's iterations (`--max-total-iterations`) stopped it.
    TotalIterations,
    /// An observer or a caller's condition stopped it.
    Stopped,
    /// Anything else (the message is in `error`).
    Error,
}

impl StopKind {
    /// The name in `runs.csv`.
    pub fn name(self) -> &'static str {
        match self {
            StopKind::Found => "found",
            StopKind::Budget => "budget",
            StopKind::TimeCap => "time-cap",
            StopKind::TotalIterations => "total-iterations",
            StopKind::Stopped => "stopped",
            StopKind::Error => "error",
        }
    }

    /// Parses [`StopKind::name`].
    pub fn parse(s: &str) -> Option<StopKind> {
        [
            StopKind::Found,
            StopKind::Budget,
            StopKind::TimeCap,
            StopKind::TotalIterations,
            StopKind::Stopped,
            StopKind::Error,
        ]
        .into_iter()
        .find(|k| k.name() == s)
    }
}

/// One run: its settings and its results (a row of `runs.csv`; the columns
/// are documented in [`csv::RUN_COLUMNS`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Instance index.
    pub instance: usize,
    /// Scenario name.
    pub scenario: String,
    /// The task.
    pub formula: String,
    /// The generator seed of the instance.
    pub instance_seed: u64,
    /// Simple or complex.
    pub class: TaskClass,
    /// Strategy.
    pub strategy: Strategy,
    /// Repeat index.
    pub repeat: usize,
    /// Planner seed.
    pub seed: u64,
    /// Whether a plan was found.
    pub found: bool,
    /// Whether the plan passes `nngtl check` (when found).
    pub valid: Option<bool>,
    /// How the run ended.
    pub stop: StopKind,
    /// Why not, when no plan was found.
    pub error: Option<String>,
    /// Prefix iterations to the first feasible prefix (the paper's n).
    pub iterations: u64,
    /// Prefix tree size then (m).
    pub nodes: usize,
    /// Planner seconds to the first feasible prefix.
    pub seconds: f64,
    /// Seconds spent running networks for the prefix tree (NN strategy), not in `seconds`.
    pub inference_seconds: f64,
    /// Length of the first feasible prefix.
    pub length: f64,
    /// The optimal prefix length of the instance, when known.
    pub optimum: Option<f64>,
    /// `length / optimum`.
    pub length_over_optimum: Option<f64>,
    /// Suffix iterations to the first feasible suffix.
    pub suffix_iterations: u64,
    /// Weighted total cost.
    pub total_cost: f64,
    /// The plan, when found (not in `runs.csv`).
    #[serde(skip)]
    pub plan: Option<PlanFile>,
}

/// One point of an anytime run: the best prefix after `iteration` prefix
/// iterations of a run refining past its first plan.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AnytimeRow {
    /// Instance index.
    pub instance: usize,
    /// Strategy.
    pub strategy: Strategy,
    /// Prefix iterations run.
    pub iteration: u64,
    /// Cheapest prefix so far.
    pub best_length: Option<f64>,
    /// `best_length / optimum`.
    pub best_over_optimum: Option<f64>,
    /// The planner's seconds to this point (the iterations' own time; the
    /// networks' apart), for OMPL's progress data (`--ompl-log`). Not in
    /// `anytime.csv` (a time, where the file is compared byte for byte
    /// across shards): `None` for rows read back.
    #[serde(skip)]
    pub seconds: Option<f64>,
}

impl PartialEq for AnytimeRow {
    /// Equal apart from the time.
    fn eq(&self, o: &AnytimeRow) -> bool {
        (
            self.instance,
            self.strategy,
            self.iteration,
            self.best_length,
            self.best_over_optimum,
        ) == (
            o.instance,
            o.strategy,
            o.iteration,
            o.best_length,
            o.best_over_optimum,
        )
    }
}

/// One generated instance.
#[derive(Clone, Debug)]
pub struct Instance {
    /// Index in the benchmark.
    pub index: usize,
    /// The generator seed (`nngtl generate --count 1 --seed <seed>` redraws it).
    pub seed: u64,
    /// The scenario.
    pub scenario: Scenario,
    /// Its optimal prefix length (`nngtl optimum`).
    pub optimum: Option<f64>,
}

/// Attempts per instance before giving up.
pub const MAX_ATTEMPTS: usize = 1000;

/// Instance `k` of the benchmark seeded `seed`: the first attempt `a` whose
/// scenario (generator seed `instance_seed(seed, k, a)`) fits the networks
/// and has an optimal prefix of at least `min_optimum`, the rule `nngtl
/// dataset` draws its training instances by (`--min-prefix`), so that the
/// networks are tested on the distribution they were trained on.
pub fn instance(seed: u64, k: usize, min_optimum: f64) -> Result<Instance, BenchError> {
    for attempt in 0..MAX_ATTEMPTS {
        let s = instance_seed(seed, k, attempt);
        let mut v = generate::generate(generate::SHIPPED_CORPUS, 1, s)?;
        let Some((_, mut scenario)) = v.pop() else {
            continue;
        };
        let Ok(problem) = problem_of(&scenario, None) else {
            continue;
        };
        if crate::nn::encode::check_fits(&problem).is_err() {
            continue;
        }
        let Ok(opt) = crate::optimum::optimum(&problem, &crate::optimum::OptimumOptions::default())
        else {
            continue;
        };
        if opt.prefix.cost < min_optimum {
            continue;
        }
        scenario.name = format!("bench-{seed}-{k:04}");
        return Ok(Instance {
            index: k,
            seed: s,
            scenario,
            optimum: Some(opt.prefix.cost),
        });
    }
    Err(BenchError::NoInstance {
        index: k,
        seed,
        min_optimum,
        attempts: MAX_ATTEMPTS,
    })
}

/// The training seeds that go with the models of `source`
/// ([`TRAINING_SEEDS_FILE`]; embedded with the shipped models), with the
/// file they came from, or `None` when a models directory has no such file.
pub fn training_seeds(source: &ModelSource) -> Result<Option<(Vec<u64>, PathBuf)>, BenchError> {
    let (path, text) = match source.training_seeds() {
        Ok(Some(found)) => found,
        Ok(None) => return Ok(None),
        Err(e) => {
            let path = match source {
                ModelSource::Dir(d) => d.join(TRAINING_SEEDS_FILE),
                ModelSource::Shipped => PathBuf::from(TRAINING_SEEDS_FILE),
            };
            return Err(BenchError::Io { path, source: e });
        }
    };
    let mut out = Vec::new();
    for (k, l) in text.lines().enumerate() {
        let l = l.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        out.push(l.parse().map_err(|_| BenchError::Csv {
            path: path.clone(),
            line: k + 1,
            message: format!("'{l}' is not a seed"),
        })?);
    }
    out.sort_unstable();
    Ok(Some((out, path)))
}

/// Refuses an instance whose seed is a training seed (`training` sorted).
pub fn check_unseen(
    instances: &[Instance],
    seed: u64,
    training: &[u64],
    file: &Path,
) -> Result<(), BenchError> {
    match instances
        .iter()
        .find(|i| training.binary_search(&i.seed).is_ok())
    {
        Some(i) => Err(BenchError::TrainingInstance {
            index: i.index,
            seed,
            instance_seed: i.seed,
            models: file.to_path_buf(),
        }),
        None => Ok(()),
    }
}

/// Plans `scenario` with `strategy` (to the first feasible prefix and its
/// suffix) and records the outcome; the instance fields are left for the
/// caller (index 0, unclassified).
pub fn run_one(
    scenario: &Scenario,
    strategy: Strategy,
    seed: u64,
    max_iterations: u64,
    time_cap_seconds: f64,
    models: Option<&Models>,
) -> RunRecord {
    let mut rec = RunRecord::empty(scenario, strategy, seed);
    let problem = match problem_of(scenario, None) {
        Ok(p) => p,
        Err(e) => {
            rec.error = Some(e.to_string());
            return rec;
        }
    };
    let mut budget = Budget::from_config(&problem.config);
    budget.max_iterations = max_iterations;
    let sampler = match strategy.sampler(&problem, models) {
        Ok(s) => s,
        Err(e) => {
            rec.error = Some(e.to_string());
            return rec;
        }
    };
    let until = Termination::from(budget).with_time_cap(cap_of(time_cap_seconds));
    let mut planner = Planner::new(&problem, sampler, NoopObserver, seed, until);
    let result = planner.run();
    rec.record(scenario, &result);
    rec
}

impl RunRecord {
    /// A run of `strategy` with `seed` on `scenario` that has not ended:
    /// no plan, stopped by an error, the instance fields left for the
    /// caller (index 0, unclassified).
    pub fn empty(scenario: &Scenario, strategy: Strategy, seed: u64) -> RunRecord {
        RunRecord {
            instance: 0,
            scenario: scenario.name.clone(),
            formula: scenario.formula.clone(),
            instance_seed: 0,
            class: TaskClass::Unclassified,
            strategy,
            repeat: 0,
            seed,
            found: false,
            valid: None,
            stop: StopKind::Error,
            error: None,
            iterations: 0,
            nodes: 0,
            seconds: 0.0,
            inference_seconds: 0.0,
            length: 0.0,
            optimum: None,
            length_over_optimum: None,
            suffix_iterations: 0,
            total_cost: 0.0,
            plan: None,
        }
    }

    /// Fills in what the planner's `result` on `scenario` says: the first
    /// prefix's figures, the plan file and whether it passes `check`, or
    /// how the run stopped and why.
    pub fn record(
        &mut self,
        scenario: &Scenario,
        result: &Result<crate::planner::Outcome, PlanError>,
    ) {
        match result {
            Ok(out) => {
                self.found = true;
                self.stop = StopKind::Found;
                self.iterations = out.stats.prefix.iterations;
                self.nodes = out.stats.prefix.nodes;
                self.seconds = out.stats.prefix.seconds;
                self.length = out.plan.prefix_cost;
                self.suffix_iterations = out.stats.suffix.iterations;
                self.total_cost = out.plan.total;
                self.inference_seconds = out.stats.prefix_inference_seconds;
                let file = PlanFile::new(
                    &scenario.name,
                    &scenario.formula,
                    self.strategy.name(),
                    self.seed,
                    &out.plan,
                    &out.stats,
                );
                self.valid = Some(
                    crate::check::check_plan(&scenario.workspace, &scenario.formula, &file).is_ok(),
                );
                self.plan = Some(file);
            }
            Err(e) => {
                self.stop = stop_kind(e, self);
                self.error = Some(e.to_string());
            }
        }
    }
}

/// How a failed run ended (a prefix budget's iterations and nodes go into `rec`).
fn stop_kind(e: &PlanError, rec: &mut RunRecord) -> StopKind {
    match e {
        PlanError::PrefixBudget { iterations, nodes } => {
            rec.iterations = *iterations;
            rec.nodes = *nodes;
            StopKind::Budget
        }
        e => match e.stop_reason() {
            Some(reason) => StopKind::of(&reason),
            None => StopKind::Error,
        },
    }
}

impl StopKind {
    /// The outcome class of a run that stopped for `reason`.
    pub fn of(reason: &StopReason) -> StopKind {
        match reason {
            StopReason::IterationBudget { .. } => StopKind::Budget,
            StopReason::TimeCap { .. } => StopKind::TimeCap,
            StopReason::TotalIterations { .. } => StopKind::TotalIterations,
            StopReason::Observer { .. } | StopReason::Condition { .. } => StopKind::Stopped,
        }
    }
}

/// A time cap in seconds as a duration (a cap too large to represent is none).
fn cap_of(seconds: f64) -> Duration {
    Duration::try_from_secs_f64(seconds).unwrap_or(Duration::MAX)
}

/// Sets the optimum of a record's instance and its length ratio.
pub fn set_optimum(rec: &mut RunRecord, optimum: Option<f64>) {
    rec.optimum = optimum;
    rec.length_over_optimum = match (rec.found, optimum) {
        (true, Some(o)) if o > 1e-6 => Some(rec.length / o),
        _ => None,
    };
}

/// Records the best prefix cost every `every` prefix iterations; stops the
/// run when the prefix tree is done (the suffix is not part of the curve).
struct Anytime {
    every: u64,
    /// (iteration, best cost, planner seconds so far).
    points: Vec<(u64, Option<f64>, f64)>,
    seconds: f64,
}

impl Observer for Anytime {
    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        if ev.phase != Phase::Prefix {
            return ControlFlow::Break(Stop::Requested {
                reason: "the anytime curve needs the prefix tree only".into(),
            });
        }
        self.seconds += ev.seconds;
        if ev.iteration.is_multiple_of(self.every) {
            self.points.push((ev.iteration, ev.best_cost, self.seconds));
        }
        CONTINUE
    }
}

/// The anytime run of one instance: the prefix tree grown for the
/// benchmark's `anytime_iterations` (refining past its first plan), its
/// best cost sampled 50 times; the scenario configured as the runs' are
/// ([`BenchParams::configure`]).
pub fn anytime_run(
    inst: &Instance,
    params: &BenchParams,
    strategy: Strategy,
    optimum: Option<f64>,
    models: Option<&Models>,
) -> Vec<AnytimeRow> {
    let (seed, iterations) = (params.seed, params.anytime_iterations);
    let Ok(scenario) = params.configure(&inst.scenario) else {
        return Vec::new();
    };
    let Ok(problem) = problem_of(&scenario, None) else {
        return Vec::new();
    };
    let Ok(sampler) = strategy.sampler(&problem, models) else {
        return Vec::new();
    };
    let budget = Budget {
        max_iterations: iterations,
        refine: iterations,
        max_suffix_trees: 1,
    };
    let obs = Anytime {
        every: (iterations / 50).max(1),
        points: Vec::new(),
        seconds: 0.0,
    };
    let until = Termination::from(budget).with_time_cap(cap_of(params.time_cap_seconds));
    let mut planner = Planner::new(&problem, sampler, obs, seed, until);
    let _ = planner.run();
    let anytime = planner.into_observer();
    anytime
        .points
        .into_iter()
        .map(|(iteration, best, seconds)| AnytimeRow {
            instance: inst.index,
            strategy,
            iteration,
            best_length: best,
            best_over_optimum: best.zip(optimum.filter(|o| *o > 1e-6)).map(|(b, o)| b / o),
            seconds: Some(seconds),
        })
        .collect()
}

/// The rows of a benchmark (or of one shard of it).
#[derive(Clone, Debug, Default)]
pub struct Rows {
    /// One per run, in the canonical order.
    pub runs: Vec<RunRecord>,
    /// The anytime points, in the canonical order.
    pub anytime: Vec<AnytimeRow>,
}

/// The instances of `params` that `shard` owns (all without a shard).
pub fn instances(params: &BenchParams, shard: Option<Slice>) -> Result<Vec<Instance>, BenchError> {
    (0..params.instances)
        .filter(|&k| shard.is_none_or(|s| s.owns(k)))
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|k| instance(params.seed, k, params.min_optimum))
        .collect()
}

/// Runs every job of `instances` on the current rayon pool, calling `tick`
/// after each; the rows come back in the canonical order whatever the
/// number of threads.
pub fn run(
    params: &BenchParams,
    instances: &[Instance],
    models: Option<&Models>,
    tick: &(dyn Fn() + Sync),
) -> Result<Rows, BenchError> {
    if params.repeats == 0 {
        return Err(BenchError::Options("repeats must be at least 1".into()));
    }
    let optima: Vec<Option<f64>> = instances.iter().map(|i| i.optimum).collect();
    let mut jobs = Vec::new();
    for (k, _) in instances.iter().enumerate() {
        for &s in &params.strategies {
            for r in 0..params.repeats {
                jobs.push((k, s, r));
            }
        }
    }
    let mut runs: Vec<RunRecord> = jobs
        .par_iter()
        .map(|&(k, s, r)| {
            let inst = &instances[k];
            let seed = params.seed.wrapping_add(r as u64);
            let mut rec = match params.configure(&inst.scenario) {
                Ok(scenario) => run_one(
                    &scenario,
                    s,
                    seed,
                    params.max_iterations,
                    params.time_cap_seconds,
                    models,
                ),
                Err(e) => {
                    let mut rec = RunRecord::empty(&inst.scenario, s, seed);
                    rec.error = Some(e);
                    rec
                }
            };
            rec.instance = inst.index;
            rec.instance_seed = inst.seed;
            rec.repeat = r;
            set_optimum(&mut rec, optima[k]);
            tick();
            rec
        })
        .collect();
    classify(&mut runs, params.simple_threshold);
    let anytime_jobs: Vec<(usize, Strategy)> = instances
        .iter()
        .enumerate()
        .filter(|(_, i)| i.index < params.anytime_instances)
        .flat_map(|(k, _)| params.strategies.iter().map(move |&s| (k, s)))
        .collect();
    let anytime: Vec<AnytimeRow> = if params.anytime_iterations == 0 {
        Vec::new()
    } else {
        anytime_jobs
            .par_iter()
            .map(|&(k, s)| {
                let rows = anytime_run(&instances[k], params, s, optima[k], models);
                tick();
                rows
            })
            .collect::<Vec<_>>()
            .into_iter()
            .flatten()
            .collect()
    };
    let mut rows = Rows { runs, anytime };
    canonical_order(params, &mut rows);
    Ok(rows)
}

/// The number of jobs [`run`] ticks for.
pub fn job_count(params: &BenchParams, instances: &[Instance]) -> usize {
    let anytime = if params.anytime_iterations == 0 {
        0
    } else {
        instances
            .iter()
            .filter(|i| i.index < params.anytime_instances)
            .count()
    };
    (instances.len() * params.repeats + anytime) * params.strategies.len()
}

/// Sets each row's class from the uniform runs of its instance.
pub fn classify(runs: &mut [RunRecord], threshold: u64) {
    let mut classes = std::collections::BTreeMap::new();
    {
        let mut by_instance: std::collections::BTreeMap<usize, Vec<&RunRecord>> =
            std::collections::BTreeMap::new();
        for r in runs.iter() {
            let v = by_instance.entry(r.instance).or_default();
            if r.strategy == Strategy::UNIFORM {
                v.push(r);
            }
        }
        for (k, v) in by_instance {
            classes.insert(k, report::classify(&v, threshold));
        }
    }
    for r in runs.iter_mut() {
        r.class = classes
            .get(&r.instance)
            .copied()
            .unwrap_or(TaskClass::Unclassified);
    }
}

/// Sorts rows by instance, then strategy (in `params` order), then repeat or
/// iteration.
pub fn canonical_order(params: &BenchParams, rows: &mut Rows) {
    let pos = |s: Strategy| params.strategies.iter().position(|&x| x == s);
    rows.runs
        .sort_by_key(|r| (r.instance, pos(r.strategy), r.repeat));
    rows.anytime
        .sort_by_key(|r| (r.instance, pos(r.strategy), r.iteration));
}

/// `bench.json`: what ran, and which shard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchFile {
    /// [`FORMAT`].
    pub format: String,
    /// The nngtl version that ran it.
    pub nngtl_version: String,
    /// The parameters.
    pub params: BenchParams,
    /// `"i/N"` for a shard, `null` for a whole benchmark (or a merged one).
    pub shard: Option<String>,
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), BenchError> {
    write_atomic(path, bytes).map_err(|source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn json(value: &impl Serialize) -> String {
    let mut s = serde_json::to_string_pretty(value).unwrap_or_default();
    s.push('\n');
    s
}

/// The files a benchmark writes into its directory.
pub const OUTPUT_FILES: [&str; 9] = [
    "bench.json",
    "runs.csv",
    "anytime.csv",
    "summary.json",
    "table.txt",
    "iterations.svg",
    "seconds.svg",
    "length-over-optimum.svg",
    "anytime.svg",
];

/// Writes every output of `rows` into `out` (created when missing; each file
/// written to a temporary name, then renamed) and returns the report.
pub fn write_outputs(
    out: &Path,
    params: &BenchParams,
    shard: Option<Slice>,
    rows: &Rows,
) -> Result<Report, BenchError> {
    std::fs::create_dir_all(out).map_err(|source| BenchError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let rep = report::report(params, &rows.runs, &rows.anytime);
    let file = BenchFile {
        format: FORMAT.into(),
        nngtl_version: env!("CARGO_PKG_VERSION").into(),
        params: params.clone(),
        shard: shard.map(|s| format!("{}/{}", s.index, s.of)),
    };
    write(&out.join("bench.json"), json(&file).as_bytes())?;
    write(&out.join("runs.csv"), csv::runs_csv(&rows.runs).as_bytes())?;
    write(
        &out.join("anytime.csv"),
        csv::anytime_csv(&rows.anytime).as_bytes(),
    )?;
    write(&out.join("summary.json"), json(&rep).as_bytes())?;
    write(&out.join("table.txt"), report::table_text(&rep).as_bytes())?;
    for (name, svg) in plots(params, &rows.runs, &rep) {
        write(&out.join(name), svg.as_bytes())?;
    }
    Ok(rep)
}

/// The four plots: n, T, len / optimum per class and strategy; the anytime curve.
fn plots(params: &BenchParams, runs: &[RunRecord], rep: &Report) -> Vec<(&'static str, String)> {
    let classes: Vec<TaskClass> = if params.strategies.contains(&Strategy::UNIFORM) {
        vec![TaskClass::Simple, TaskClass::Complex]
    } else {
        vec![TaskClass::Unclassified]
    };
    let rows_of = |f: &dyn Fn(&RunRecord) -> Option<f64>| -> Vec<plot::BoxRow> {
        let mut out = Vec::new();
        for &c in &classes {
            for &s in &params.strategies {
                let of: Vec<&RunRecord> = runs
                    .iter()
                    .filter(|r| r.class == c && r.strategy == s)
                    .collect();
                let found = of.iter().filter(|r| r.found).count();
                let label = match c {
                    TaskClass::Unclassified => format!("{s} ({found}/{})", of.len()),
                    _ => format!("{} · {s} ({found}/{})", c.name(), of.len()),
                };
                out.push(plot::BoxRow {
                    label,
                    strategy: s,
                    values: of.iter().filter(|r| r.found).filter_map(|r| f(r)).collect(),
                });
            }
        }
        out
    };
    let series: Vec<plot::Series> = params
        .strategies
        .iter()
        .map(|&s| plot::Series {
            label: format!(
                "{s}: median over {} instances of best prefix / optimum",
                rep.anytime
                    .iter()
                    .find(|p| p.strategy == s)
                    .map_or(0, |p| p.instances)
            ),
            strategy: s,
            points: rep
                .anytime
                .iter()
                .filter(|p| p.strategy == s)
                .filter_map(|p| p.median_over_optimum.map(|m| (p.iteration as f64, m)))
                .collect(),
        })
        .collect();
    vec![
        (
            "iterations.svg",
            plot::box_plot(
                "n: iterations to the first feasible prefix",
                "iterations (log scale); box 25-75 %, whiskers 5-95 %, bar median, dot mean",
                true,
                &rows_of(&|r| Some(r.iterations as f64)),
            ),
        ),
        (
            "seconds.svg",
            plot::box_plot(
                "T: seconds to the first feasible prefix (planner + networks)",
                "seconds (log scale)",
                true,
                &rows_of(&|r| Some(r.seconds + r.inference_seconds)),
            ),
        ),
        (
            "length-over-optimum.svg",
            plot::box_plot(
                "First-prefix length over the optimal prefix",
                "length / optimum (1 = optimal)",
                false,
                &rows_of(&|r| r.length_over_optimum),
            ),
        ),
        (
            "anytime.svg",
            plot::line_plot(
                "Anytime: best prefix while refining (--refine), over the optimum",
                "prefix iterations (log scale)",
                "best / optimum",
                true,
                Some(1.0),
                &series,
            ),
        ),
    ]
}

fn read(path: &Path) -> Result<String, BenchError> {
    std::fs::read_to_string(path).map_err(|source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads the shards in `dirs` and combines them into the rows of the whole
/// benchmark: every shard of one benchmark (same parameters, same N), each
/// exactly once.
pub fn merge(dirs: &[PathBuf]) -> Result<(BenchParams, Rows), BenchError> {
    let mut params: Option<BenchParams> = None;
    let mut seen: Vec<Option<PathBuf>> = Vec::new();
    let mut rows = Rows::default();
    for dir in dirs {
        let bench_json = dir.join("bench.json");
        let file: BenchFile =
            serde_json::from_str(&read(&bench_json)?).map_err(|e| BenchError::Dir {
                path: bench_json.clone(),
                message: format!("not a benchmark's bench.json: {e}"),
            })?;
        if file.format != FORMAT {
            return Err(BenchError::Dir {
                path: bench_json,
                message: format!("format '{}', expected '{FORMAT}'", file.format),
            });
        }
        let shard: Slice = file
            .shard
            .as_deref()
            .ok_or_else(|| BenchError::Dir {
                path: dir.clone(),
                message: "not a shard (bench.json has no shard); merge takes the directories of sharded runs".into(),
            })?
            .parse()
            .map_err(|e: String| BenchError::Dir {
                path: bench_json.clone(),
                message: e,
            })?;
        match &params {
            None => {
                params = Some(file.params.clone());
                seen = vec![None; shard.of];
            }
            Some(p) if *p != file.params => {
                return Err(BenchError::Dir {
                    path: dir.clone(),
                    message: format!(
                        "ran with other parameters than {} (compare their bench.json)",
                        dirs[0].display()
                    ),
                });
            }
            Some(_) => {}
        }
        if shard.of != seen.len() {
            return Err(BenchError::Dir {
                path: dir.clone(),
                message: format!(
                    "shard {}/{} does not belong to a benchmark in {} shards",
                    shard.index,
                    shard.of,
                    seen.len()
                ),
            });
        }
        if let Some(other) = &seen[shard.index - 1] {
            return Err(BenchError::Dir {
                path: dir.clone(),
                message: format!(
                    "shard {}/{} is also in {}",
                    shard.index,
                    shard.of,
                    other.display()
                ),
            });
        }
        seen[shard.index - 1] = Some(dir.clone());
        let runs_path = dir.join("runs.csv");
        let runs = csv::read_runs(&runs_path, &read(&runs_path)?)?;
        if let Some(r) = runs.iter().find(|r| !shard.owns(r.instance)) {
            return Err(BenchError::Dir {
                path: runs_path,
                message: format!(
                    "instance {} does not belong to shard {}/{}",
                    r.instance, shard.index, shard.of
                ),
            });
        }
        rows.runs.extend(runs);
        let any_path = dir.join("anytime.csv");
        rows.anytime
            .extend(csv::read_anytime(&any_path, &read(&any_path)?)?);
    }
    let Some(params) = params else {
        return Err(BenchError::Options(
            "bench merge: no directories given".into(),
        ));
    };
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, d)| d.is_none())
        .map(|(k, _)| format!("{}/{}", k + 1, seen.len()))
        .collect();
    if !missing.is_empty() {
        return Err(BenchError::Options(format!(
            "bench merge: shard(s) {} missing",
            missing.join(", ")
        )));
    }
    let expected = params.instances * params.strategies.len() * params.repeats;
    if rows.runs.len() != expected {
        return Err(BenchError::Options(format!(
            "bench merge: {} runs in the shards, expected {expected} ({} instances x {} strategies x {} repeats)",
            rows.runs.len(),
            params.instances,
            params.strategies.len(),
            params.repeats
        )));
    }
    canonical_order(&params, &mut rows);
    Ok((params, rows))
}
