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
use crate::tree::Phase;

/// Records the time of each iteration against the tree size, in windows
/// starting at given sizes.
#[derive(Debug)]
pub struct IterationTimer {
    sizes: Vec<usize>,
    window: usize,
    /// Whether only the suffix trees' iterations count.
    suffix_only: bool,
    /// `(size, seconds of each iteration in the window)`.
    pub samples: Vec<(usize, Vec<f64>)>,
}

impl IterationTimer {
    /// Times `window` iterations from each size in `sizes` (ascending).
    pub fn new(sizes: &[usize], window: usize) -> IterationTimer {
        IterationTimer {
            sizes: sizes.to_vec(),
            window,
            suffix_only: false,
            samples: sizes.iter().map(|&s| (s, Vec::new())).collect(),
        }
    }

    /// Times only the suffix trees' iterations (the prefix tree's pass).
    pub fn suffix_only(mut self) -> IterationTimer {
        self.suffix_only = true;
        self
    }

    /// Whether every window is full.
    pub fn done(&self) -> bool {
        self.samples.iter().all(|(_, v)| v.len() >= self.window)
    }
}

impl Observer for IterationTimer {
    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        if self.suffix_only && ev.phase == Phase::Prefix {
            return CONTINUE;
        }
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

/// Which trees a timing run grows and times.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Workload {
    /// The prefix tree, with no refinement: for [`WALLED_SCENARIO`], which
    /// never finds a goal.
    Grow,
    /// The prefix tree, refining past its first goal: for
    /// [`GOALS_SCENARIO`] and [`STATES_SCENARIO`], where goals pile up.
    Refine,
    /// The (one) suffix tree, refining past its first cycle, timed alone
    /// (the prefix tree refines as long first, untimed): for
    /// [`CYCLE_SCENARIO`], a recurrence task.
    RefineSuffix,
}

/// Grows the trees of `scenario` with `strategy` as `workload` says and
/// returns the median seconds per iteration once the timed tree holds each
/// of `sizes` nodes.
pub fn time_per_iteration(
    scenario: &Scenario,
    strategy: Strategy,
    sizes: &[usize],
    window: usize,
    seed: u64,
    models: Option<&crate::nn::Models>,
    workload: Workload,
) -> Result<Vec<(usize, f64)>, TimingError> {
    let problem = problem_of(scenario, None)?;
    let max = sizes.iter().copied().max().unwrap_or(0);
    let enough = (max as u64 + window as u64) * 4;
    let budget = Budget {
        max_iterations: enough,
        refine: if workload == Workload::Grow {
            0
        } else {
            enough
        },
        max_suffix_trees: 1,
    };
    let sampler = strategy.sampler(&problem, models)?;
    let timer = IterationTimer::new(sizes, window);
    let timer = match workload {
        Workload::RefineSuffix => timer.suffix_only(),
        _ => timer,
    };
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

/// A recurrence task (patrol two regions, the shipped patrol's shape):
/// its suffix tree, rooted at the prefix's goal, grows around the cycle
/// where biased sampling concentrates its nodes (the near sets grow): the
/// workload for [`Workload::RefineSuffix`] that showed the growth of long
/// refinements (issue 22).
pub const CYCLE_SCENARIO: &str = r#"name = "cycle"
formula = "[]<> l1 && []<> l2"

[workspace]
bounds = [[0.0, 0.0], [1.0, 1.0]]
start = [0.5, 0.1]

[[workspace.obstacles]]
polygon = [[0.45, 0.3], [0.55, 0.3], [0.55, 0.7], [0.45, 0.7]]

[[workspace.regions]]
label = "l1"
polygon = [[0.1, 0.4], [0.2, 0.4], [0.2, 0.5], [0.1, 0.5]]

[[workspace.regions]]
label = "l2"
polygon = [[0.8, 0.4], [0.9, 0.4], [0.9, 0.5], [0.8, 0.5]]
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
        let sampler = Strategy::UNIFORM.sampler(&problem, None).expect("sampler");
        let mut planner = Planner::new(&problem, sampler, crate::planner::NoopObserver, 1, budget);
        let outcome = planner.run().expect("a plan");
        // The prefix tree at its first goal: nodes over iterations.
        let (it, nodes) = (outcome.stats.prefix.iterations, outcome.stats.prefix.nodes);
        assert!(
            nodes as f64 > 1.5 * it as f64,
            "{nodes} nodes in {it} iterations"
        );
        let t = time_per_iteration(
            &sc,
            Strategy::UNIFORM,
            &[100, 400],
            20,
            1,
            None,
            Workload::Refine,
        )
        .expect("timing");
        assert_eq!(t.iter().map(|x| x.0).collect::<Vec<_>>(), [100, 400]);
        assert!(t.iter().all(|x| x.1 > 0.0 && x.1.is_finite()), "{t:?}");
    }

    /// The cycle workload times the suffix tree only: every timed iteration
    /// is a suffix tree's (an observer that also counted the prefix tree's
    /// would fill the small windows there first), at each size asked.
    #[test]
    fn the_cycle_workload_times_the_suffix_tree() {
        let sc = Scenario::from_toml_str(CYCLE_SCENARIO, "<built-in>").expect("scenario");
        let t = time_per_iteration(
            &sc,
            Strategy::BIASED,
            &[50, 300],
            20,
            1,
            None,
            Workload::RefineSuffix,
        )
        .expect("timing");
        assert_eq!(t.iter().map(|x| x.0).collect::<Vec<_>>(), [50, 300]);
        assert!(t.iter().all(|x| x.1 > 0.0 && x.1.is_finite()), "{t:?}");
        // Beside a probe of the phases: the windows (from size 1) fill only
        // once a suffix tree runs, so the run stops there; a timer that
        // counted the prefix tree would stop it in the prefix tree.
        let problem = problem_of(&sc, None).expect("problem");
        let budget = Budget {
            max_iterations: 4000,
            refine: 4000,
            max_suffix_trees: 1,
        };
        for (suffix_only, stops_in_suffix) in [(true, true), (false, false)] {
            let timer = IterationTimer::new(&[1], 50);
            let timer = if suffix_only {
                timer.suffix_only()
            } else {
                timer
            };
            let sampler = Strategy::BIASED.sampler(&problem, None).expect("sampler");
            let mut planner =
                Planner::new(&problem, sampler, (timer, Phases::default()), 1, budget);
            let _ = planner.run();
            let (timer, phases) = planner.into_observer();
            assert!(timer.done(), "suffix_only {suffix_only}");
            assert_eq!(
                phases.0.last().is_some_and(|p| *p != Phase::Prefix),
                stops_in_suffix,
                "suffix_only {suffix_only}: {} prefix iterations",
                phases.0.iter().filter(|p| **p == Phase::Prefix).count()
            );
        }
    }

    /// The phase of every iteration.
    #[derive(Default)]
    struct Phases(Vec<Phase>);

    impl Observer for Phases {
        fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
            self.0.push(ev.phase);
            CONTINUE
        }
    }
}
