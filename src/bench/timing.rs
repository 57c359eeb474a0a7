//! The time per iteration against the tree size (`nngtl bench --tree-sizes`),
//! on a scenario whose tree never reaches its goal.

use std::ops::ControlFlow;

use super::report::Center;
use crate::planner::observer::IterationDone;
use crate::planner::observer::{CONTINUE, Flow};
use crate::planner::{Budget, Observer, Planner, Stop};
use crate::problem::Scenario;
use crate::problem::{LoadError, problem_of};
use crate::sampling::{Strategy, StrategyError};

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
    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        for (k, &s) in self.sizes.iter().enumerate() {
            let v = &mut self.samples[k].1;
            if ev.tree_size >= s && v.len() < self.window {
                v.push(ev.seconds);
            }
        }
        if self.done() {
            ControlFlow::Break(Stop::Requested {
                reason: "every timing window is full".into(),
            })
        } else {
            CONTINUE
        }
    }
}

/// Grows one prefix tree of `scenario` with `strategy` and returns the
/// median seconds per iteration once the tree holds each of `sizes` nodes.
/// For [`WALLED_SCENARIO`] (`refine` false) the tree never finds a goal; for
/// [`GOALS_SCENARIO`] (`refine` true) it refines past its first goal while
/// goals pile up, so the cost of goal bookkeeping shows.
pub fn time_per_iteration(
    scenario: &Scenario,
    strategy: Strategy,
    sizes: &[usize],
    window: usize,
    seed: u64,
    models: Option<&crate::nn::Models>,
    refine: bool,
) -> Result<Vec<(usize, f64)>, TimingError> {
    let problem = problem_of(scenario, None)?;
    let max = sizes.iter().copied().max().unwrap_or(0);
    let enough = (max as u64 + window as u64) * 4;
    let budget = Budget {
        max_iterations: enough,
        refine: if refine { enough } else { 0 },
        max_suffix_trees: 1,
    };
    let sampler = strategy.sampler(&problem, models)?;
    let timer = IterationTimer::new(sizes, window);
    let mut planner = Planner::new(&problem, sampler, timer, seed, budget);
    // The timer stops the run once its windows are full (`PlanError::Stopped`).
    let _ = planner.run();
    let timer = planner.into_observer();
    Ok(timer
        .samples
        .into_iter()
        .map(|(s, mut v)| (s, Center::of(&mut v).median))
        .collect())
}

/// Why a timing workload could not run.
#[derive(Debug, thiserror::Error)]
pub enum TimingError {
    /// The workload's scenario does not make a problem.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The strategy cannot be built (e.g. its models).
    #[error(transparent)]
    Strategy(#[from] StrategyError),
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

/// A scenario whose goal region covers the right half of the workspace, so a
/// refining prefix tree keeps finding goals (about half its nodes): the
/// workload for [`time_per_iteration`] with `refine`.
pub const GOALS_SCENARIO: &str = r#"name = "many-goals"
formula = "<> l1"

[workspace]
bounds = [[0.0, 0.0], [1.0, 1.0]]
start = [0.1, 0.1]

[[workspace.obstacles]]
polygon = [[0.2, 0.2], [0.4, 0.2], [0.4, 0.3], [0.2, 0.3]]

[[workspace.regions]]
label = "l1"
polygon = [[0.5, 0.0], [1.0, 0.0], [1.0, 1.0], [0.5, 1.0]]
"#;

/// A refining tree with several automaton states per point: three regions
/// covering most of the workspace and a task that must visit all three, so
/// an extension adds a node for each of the several states its neighbours
/// reach, and goals pile up once all three are visited: the workload for
/// [`time_per_iteration`] with `refine` that showed the growth of long
/// refinements (issue 22).
pub const STATES_SCENARIO: &str = r#"name = "many-states"
formula = "<> l1 && <> l2 && <> l3"

[workspace]
bounds = [[0.0, 0.0], [1.0, 1.0]]
start = [0.05, 0.05]

[[workspace.obstacles]]
polygon = [[0.45, 0.45], [0.55, 0.45], [0.55, 0.55], [0.45, 0.55]]

[[workspace.regions]]
label = "l1"
polygon = [[0.0, 0.5], [0.4, 0.5], [0.4, 1.0], [0.0, 1.0]]

[[workspace.regions]]
label = "l2"
polygon = [[0.6, 0.5], [1.0, 0.5], [1.0, 1.0], [0.6, 1.0]]

[[workspace.regions]]
label = "l3"
polygon = [[0.6, 0.0], [1.0, 0.0], [1.0, 0.4], [0.6, 0.4]]
"#;

#[cfg(test)]
mod tests {
    use super::*;

    /// The states workload does what it is for: its extensions add several
    /// nodes (automaton states) per point, and its refining tree is timed at
    /// each size asked.
    #[test]
    fn the_states_workload_adds_several_states_per_point() {
        let sc = Scenario::from_toml_str(STATES_SCENARIO, "<built-in>").expect("scenario");
        let problem = problem_of(&sc, None).expect("problem");
        let budget = Budget {
            max_iterations: 4000,
            refine: 300,
            max_suffix_trees: 1,
        };
        let sampler = Strategy::Uniform.sampler(&problem, None).expect("sampler");
        let mut planner = Planner::new(&problem, sampler, crate::planner::NoopObserver, 1, budget);
        let outcome = planner.run().expect("a plan");
        // The prefix tree at its first goal: nodes over iterations.
        let (it, nodes) = (outcome.stats.prefix.iterations, outcome.stats.prefix.nodes);
        assert!(
            nodes as f64 > 1.5 * it as f64,
            "{nodes} nodes in {it} iterations"
        );
        let t = time_per_iteration(&sc, Strategy::Uniform, &[100, 400], 20, 1, None, true)
            .expect("timing");
        assert_eq!(t.iter().map(|x| x.0).collect::<Vec<_>>(), [100, 400]);
        assert!(t.iter().all(|x| x.1 > 0.0 && x.1.is_finite()), "{t:?}");
    }
}
