//! A strategy that is not in the crate, with the whole `nngtl` command line
//! around it: goal-biased uniform sampling, the classic RRT* baseline. With
//! probability `goal_bias` a draw lands inside one of the task's regions
//! (uniform over its free part), else uniform over the free space. The file
//! is the whole strategy: its settings (`[sampler.goal-biased]`), a
//! [`Sampler`], its [`Decision`] (which explains and draws itself), and one
//! registration; the planner, the observer trait, the recorder and every
//! harness are untouched.
//!
//! ```text
//! cargo run --example goal_biased -- plan scenarios/case_study.toml --strategy goal-biased
//! cargo run --example goal_biased -- compare scenarios/case_study.toml \
//!     --strategies goal-biased,biased,nn --record side_by_side.rrd
//! cargo run --example goal_biased -- bench --strategies uniform,goal-biased,biased --out bench-gb
//! cargo run --example goal_biased -- reproduce side_by_side.rrd
//! cargo run --example goal_biased -- plan scenarios/case_study.toml \
//!     --strategy goal-biased --set goal-biased.goal_bias=0.3
//! ```

use std::process::ExitCode;

use rand::Rng;
use serde::{Deserialize, Serialize};

use nngtl::problem::Problem;
use nngtl::sampling::sketch::{Frame, Role, Sketch};
use nngtl::sampling::{
    Decision, Names, PlannerRng, Registry, SampleContext, Sampler, Settings, StrategyDef,
};
use nngtl::workspace::Point;

/// `[sampler.goal-biased]`: the strategy's own settings, with defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct GoalBiasedSettings {
    /// The probability that a draw aims at one of the task's regions.
    goal_bias: f64,
    /// Draws inside a region's bounding box before giving up on it.
    tries: usize,
}

impl Default for GoalBiasedSettings {
    fn default() -> Self {
        GoalBiasedSettings {
            goal_bias: 0.1,
            tries: 64,
        }
    }
}

impl Settings for GoalBiasedSettings {
    fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return Err(("goal_bias", format!("{} is not in [0, 1]", self.goal_bias)));
        }
        if self.tries == 0 {
            return Err(("tries", "must be at least 1".to_string()));
        }
        Ok(())
    }
}

/// The registration: a name, a line of help, a colour and how to build the
/// sampler from the problem and the resolved settings.
const GOAL_BIASED: StrategyDef<GoalBiasedSettings> = StrategyDef::new(
    "goal-biased",
    "goal-biased uniform sampling (RRT*'s classic baseline; examples/goal_biased.rs)",
    |problem, settings, _resources| Ok(Box::new(GoalBiasedSampler::new(problem, settings))),
)
.color([255, 127, 14]);

fn main() -> ExitCode {
    match Registry::builtin().register(GOAL_BIASED) {
        Ok(registry) => nngtl::cli::main_with(registry),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Why a goal-biased sample was drawn.
#[derive(Clone, Debug, Default, PartialEq)]
struct GoalBiasedDecision {
    /// The region drawn in (index, label), when the coin chose a region.
    region: Option<(usize, String)>,
    /// The region's centre, for the drawing.
    centre: Option<Point>,
    /// The coin chose a region, but no free point of it was found.
    missed: bool,
    /// The settings it was drawn with (for its account).
    goal_bias: f64,
    tries: usize,
}

impl Decision for GoalBiasedDecision {
    fn headline(&self, _names: &Names<'_>) -> String {
        match (&self.region, self.missed) {
            (Some((_, label)), false) => format!("goal bias: uniform inside {label}"),
            (Some((_, label)), true) => {
                format!("goal bias toward {label}, no free point found: uniform sample")
            }
            (None, _) => "uniform sample (the goal-bias coin said no)".to_string(),
        }
    }

    fn details(&self, _names: &Names<'_>, out: &mut String) {
        let line = match (&self.region, self.missed) {
            (Some((_, label)), false) => format!(
                "- **Goal bias.** With probability {} a draw lands in one of the \
                 task's regions: `{label}`, uniform over its free part.\n",
                self.goal_bias
            ),
            (Some((_, label)), true) => format!(
                "- **Goal bias.** The coin chose `{label}`, but {} draws in its box found \
                 no free point of it: uniform over the free space.\n",
                self.tries
            ),
            (None, _) => format!(
                "- **Uniform.** The goal-bias coin (p = {}) said no: uniform over the \
                 free space.\n",
                self.goal_bias
            ),
        };
        out.push_str(&line);
    }

    fn sketch(&self, _frame: &Frame<'_>, out: &mut dyn Sketch) {
        if let (Some(c), false) = (self.centre, self.missed) {
            out.point(c, Role::Target, "goal region");
        }
    }
}

/// Goal-biased uniform sampling over the regions the task names.
#[derive(Debug)]
struct GoalBiasedSampler {
    /// The regions whose label the formula reads.
    regions: Vec<usize>,
    settings: GoalBiasedSettings,
    last: GoalBiasedDecision,
}

impl GoalBiasedSampler {
    fn new(problem: &Problem, settings: &GoalBiasedSettings) -> GoalBiasedSampler {
        let regions = (0..problem.workspace.regions.len())
            .filter(|&r| problem.region_letter(r) != 0)
            .collect();
        GoalBiasedSampler {
            regions,
            settings: settings.clone(),
            last: GoalBiasedDecision::default(),
        }
    }
}

impl Sampler for GoalBiasedSampler {
    fn name(&self) -> &'static str {
        "goal-biased"
    }

    fn decision(&self) -> &dyn Decision {
        &self.last
    }

    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Point {
        let problem = ctx.problem;
        let GoalBiasedSettings { goal_bias, tries } = self.settings;
        self.last = GoalBiasedDecision {
            goal_bias,
            tries,
            ..GoalBiasedDecision::default()
        };
        if !self.regions.is_empty() && rng.random_bool(goal_bias) {
            let r = self.regions[rng.random_range(0..self.regions.len())];
            let region = &problem.workspace.regions[r];
            let b = region.polygon.aabb();
            self.last.region = Some((r, region.label.clone()));
            self.last.centre = Some(region.polygon.centroid());
            for _ in 0..tries {
                let p = Point::new(
                    b.min.x + rng.random::<f64>() * (b.max.x - b.min.x),
                    b.min.y + rng.random::<f64>() * (b.max.y - b.min.y),
                );
                if problem.workspace.region_at(&p) == Some(r) && problem.is_free(&p) {
                    return p;
                }
            }
            self.last.missed = true;
        }
        problem.workspace.sample_free(rng)
    }
}
