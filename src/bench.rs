//! `nngtl bench`: runs strategies over generated instances and writes one row
//! per run (OMPL-style: every setting with every result), then summarises;
//! and measures the time per iteration at given tree sizes.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::planner::observer::IterationDone;
use crate::planner::plan::PlanFile;
use crate::planner::{Budget, NoopObserver, Observer, Planner};
use crate::task::{self, Strategy};
use crate::workspace::Scenario;

/// One run: its settings and its results.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Scenario name.
    pub scenario: String,
    /// The task.
    pub formula: String,
    /// Strategy.
    pub strategy: String,
    /// Seed.
    pub seed: u64,
    /// Iteration budget per tree.
    pub max_iterations: u64,
    /// Whether a plan was found.
    pub found: bool,
    /// Why not, when no plan was found.
    pub error: Option<String>,
    /// Prefix iterations to the first feasible prefix (the paper's n).
    pub prefix_iterations: u64,
    /// Prefix tree size then (m).
    pub prefix_nodes: usize,
    /// Seconds to the first feasible prefix (T).
    pub prefix_seconds: f64,
    /// Length of the first feasible prefix.
    pub prefix_cost: f64,
    /// Suffix iterations to the first feasible suffix.
    pub suffix_iterations: u64,
    /// Weighted total cost.
    pub total_cost: f64,
    /// Seconds spent running networks (NN strategy), not in `prefix_seconds`.
    #[serde(default)]
    pub inference_seconds: f64,
    /// Whether the plan passes `nngtl check` (when found).
    #[serde(default)]
    pub valid: Option<bool>,
    /// The optimal prefix length of the instance (`nngtl optimum`), when known.
    #[serde(default)]
    pub optimum_prefix: Option<f64>,
    /// `prefix_cost / optimum_prefix`.
    #[serde(default)]
    pub length_over_optimum: Option<f64>,
    /// The plan, when found.
    #[serde(skip)]
    pub plan: Option<PlanFile>,
}

/// Plans `scenario` with `strategy` and records the outcome.
pub fn run_one(
    scenario: &Scenario,
    strategy: Strategy,
    seed: u64,
    max_iterations: u64,
    models: Option<&crate::nn::Models>,
) -> RunRecord {
    let mut rec = RunRecord {
        scenario: scenario.name.clone(),
        formula: scenario.formula.clone(),
        strategy: strategy.name().to_string(),
        seed,
        max_iterations,
        found: false,
        error: None,
        prefix_iterations: 0,
        prefix_nodes: 0,
        prefix_seconds: 0.0,
        prefix_cost: 0.0,
        suffix_iterations: 0,
        total_cost: 0.0,
        inference_seconds: 0.0,
        valid: None,
        optimum_prefix: None,
        length_over_optimum: None,
        plan: None,
    };
    let problem = match task::problem_of(scenario, None) {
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
    let mut planner = Planner::new(&problem, sampler, NoopObserver, seed, budget);
    match planner.run() {
        Ok(out) => {
            rec.found = true;
            rec.prefix_iterations = out.stats.prefix.iterations;
            rec.prefix_nodes = out.stats.prefix.nodes;
            rec.prefix_seconds = out.stats.prefix.seconds;
            rec.prefix_cost = out.plan.prefix_cost;
            rec.suffix_iterations = out.stats.suffix.iterations;
            rec.total_cost = out.plan.total;
            rec.inference_seconds = out.stats.inference_seconds;
            let file = PlanFile::new(
                &scenario.name,
                &scenario.formula,
                strategy.name(),
                seed,
                &out.plan,
                &out.stats,
            );
            rec.valid = Some(
                crate::check::check_plan(&scenario.workspace, &scenario.formula, &file).is_ok(),
            );
            rec.plan = Some(file);
        }
        Err(e) => rec.error = Some(e.to_string()),
    }
    rec
}

/// The optimal prefix length of `scenario` (`nngtl optimum` at its default
/// resolution), `None` when there is none.
pub fn optimum_prefix(scenario: &Scenario) -> Option<f64> {
    let p = task::problem_of(scenario, None).ok()?;
    crate::optimum::optimum(&p, &crate::optimum::OptimumOptions::default())
        .ok()
        .map(|o| o.prefix.cost)
}

/// Sets the optimum of a record's instance and its length ratio.
pub fn set_optimum(rec: &mut RunRecord, optimum: Option<f64>) {
    rec.optimum_prefix = optimum;
    rec.length_over_optimum = match (rec.found, optimum) {
        (true, Some(o)) if o > 1e-6 => Some(rec.prefix_cost / o),
        _ => None,
    };
}

/// Median and mean of a sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Center {
    /// Median.
    pub median: f64,
    /// Mean.
    pub mean: f64,
}

impl Center {
    /// Of `values` (zeros when empty).
    pub fn of(values: &mut [f64]) -> Center {
        if values.is_empty() {
            return Center {
                median: 0.0,
                mean: 0.0,
            };
        }
        values.sort_by(f64::total_cmp);
        let n = values.len();
        let median = if n % 2 == 1 {
            values[n / 2]
        } else {
            (values[n / 2 - 1] + values[n / 2]) / 2.0
        };
        Center {
            median,
            mean: values.iter().sum::<f64>() / n as f64,
        }
    }
}

/// Figures of one strategy over a set of runs (first feasible prefix).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Strategy.
    pub strategy: String,
    /// Runs.
    pub runs: usize,
    /// Runs with a plan.
    pub found: usize,
    /// Prefix iterations over the runs with a plan.
    pub iterations: Center,
    /// Prefix nodes.
    pub nodes: Center,
    /// Prefix seconds.
    pub seconds: Center,
    /// Prefix length.
    pub length: Center,
    /// Prefix seconds plus inference seconds.
    pub seconds_with_inference: Center,
    /// First-prefix length over the optimal prefix.
    pub length_over_optimum: Center,
    /// Plans that pass `nngtl check`.
    pub valid: usize,
}

/// Summarises the records of `strategy`.
pub fn summarize(records: &[RunRecord], strategy: &str) -> Summary {
    let ok: Vec<&RunRecord> = records
        .iter()
        .filter(|r| r.strategy == strategy && r.found)
        .collect();
    let col = |f: &dyn Fn(&RunRecord) -> f64| -> Center {
        let mut v: Vec<f64> = ok.iter().map(|r| f(r)).collect();
        Center::of(&mut v)
    };
    Summary {
        strategy: strategy.to_string(),
        runs: records.iter().filter(|r| r.strategy == strategy).count(),
        found: ok.len(),
        iterations: col(&|r| r.prefix_iterations as f64),
        nodes: col(&|r| r.prefix_nodes as f64),
        seconds: col(&|r| r.prefix_seconds),
        length: col(&|r| r.prefix_cost),
        seconds_with_inference: col(&|r| r.prefix_seconds + r.inference_seconds),
        length_over_optimum: {
            let mut v: Vec<f64> = ok.iter().filter_map(|r| r.length_over_optimum).collect();
            Center::of(&mut v)
        },
        valid: ok.iter().filter(|r| r.valid == Some(true)).count(),
    }
}

/// Records the time of each iteration against the tree size, in windows
/// starting at given sizes.
#[derive(Debug)]
pub struct IterationTimer {
    sizes: Vec<usize>,
    window: usize,
    /// `(size, seconds of each iteration in the window)`.
    pub samples: Vec<(usize, Vec<f64>)>,
}

impl IterationTimer {
    /// Times `window` iterations from each size in `sizes` (ascending).
    pub fn new(sizes: &[usize], window: usize) -> IterationTimer {
        IterationTimer {
            sizes: sizes.to_vec(),
            window,
            samples: sizes.iter().map(|&s| (s, Vec::new())).collect(),
        }
    }

    /// Whether every window is full.
    pub fn done(&self) -> bool {
        self.samples.iter().all(|(_, v)| v.len() >= self.window)
    }
}

impl Observer for IterationTimer {
    fn iteration_done(&mut self, ev: &IterationDone) {
        for (k, &s) in self.sizes.iter().enumerate() {
            let v = &mut self.samples[k].1;
            if ev.tree_size >= s && v.len() < self.window {
                v.push(ev.seconds);
            }
        }
    }
}

/// Grows one prefix tree of `scenario` (whose task should not be met, so the
/// tree keeps growing) with `strategy` and returns the median seconds per
/// iteration once the tree holds each of `sizes` nodes.
pub fn time_per_iteration(
    scenario: &Scenario,
    strategy: Strategy,
    sizes: &[usize],
    window: usize,
    seed: u64,
    models: Option<&crate::nn::Models>,
) -> Result<Vec<(usize, f64)>, task::TaskError> {
    let problem = task::problem_of(scenario, None)?;
    let max = sizes.iter().copied().max().unwrap_or(0);
    let budget = Budget {
        max_iterations: (max as u64 + window as u64) * 4,
        refine: 0,
        max_suffix_trees: 1,
    };
    let sampler = strategy.sampler(&problem, models)?;
    let timer = IterationTimer::new(sizes, window);
    let mut planner = Planner::new(&problem, sampler, timer, seed, budget);
    let started = Instant::now();
    let _ = planner.run();
    let _ = started;
    let timer = planner.into_observer();
    Ok(timer
        .samples
        .into_iter()
        .map(|(s, mut v)| (s, Center::of(&mut v).median))
        .collect())
}

/// A scenario whose only region is walled in, so the prefix tree never finds a
/// goal and keeps growing: the workload for [`time_per_iteration`].
pub const WALLED_SCENARIO: &str = r#"name = "walled"
formula = "<> l1"

[workspace]
bounds = [[0.0, 0.0], [1.0, 1.0]]
start = [0.1, 0.1]

[[workspace.obstacles]]
polygon = [[0.6, 0.6], [1.0, 0.6], [1.0, 0.65], [0.6, 0.65]]

[[workspace.obstacles]]
polygon = [[0.6, 0.65], [0.65, 0.65], [0.65, 1.0], [0.6, 1.0]]

[[workspace.obstacles]]
polygon = [[0.2, 0.2], [0.4, 0.2], [0.4, 0.3], [0.2, 0.3]]

[[workspace.regions]]
label = "l1"
polygon = [[0.8, 0.8], [0.9, 0.8], [0.9, 0.9], [0.8, 0.9]]
"#;
