//! A strategy that is not in the crate, plugged into the planner and the
//! recorder as they are: goal-biased uniform sampling, the classic RRT*
//! baseline. With probability `GOAL_BIAS` a draw lands inside one of the
//! task's regions (uniform over its free part), else uniform over the free
//! space. The file is the whole strategy: a [`Sampler`], its [`Decision`]
//! (which explains and draws itself), and a `main` that plans and records
//! a run; the planner, the observer trait and the recorder are untouched.
//!
//! ```text
//! cargo run --example goal_biased -- [SCENARIO] [--seed N] [--record FILE.rrd]
//! ```
//!
//! Defaults: `scenarios/case_study.toml`, seed 1, no recording.

use std::path::PathBuf;
use std::process::ExitCode;

use rand::Rng;

use nngtl::planner::{Budget, Planner};
use nngtl::problem::{Problem, load_problem};
use nngtl::recording::{Recording, RecordingHeader, RunSpec};
use nngtl::sampling::sketch::{Frame, Role, Sketch};
use nngtl::sampling::{Decision, Names, PlannerRng, SampleContext, Sampler};
use nngtl::workspace::Point;

/// The probability that a draw aims at one of the task's regions.
const GOAL_BIAS: f64 = 0.1;
/// Draws inside a region's bounding box before giving up on it.
const TRIES: usize = 64;

/// Why a goal-biased sample was drawn.
#[derive(Clone, Debug, Default, PartialEq)]
struct GoalBiasedDecision {
    /// The region drawn in (index, label), when the coin chose a region.
    region: Option<(usize, String)>,
    /// The region's centre, for the drawing.
    centre: Option<Point>,
    /// The coin chose a region, but no free point of it was found.
    missed: bool,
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
                "- **Goal bias.** With probability {GOAL_BIAS} a draw lands in one of the \
                 task's regions: `{label}`, uniform over its free part.\n"
            ),
            (Some((_, label)), true) => format!(
                "- **Goal bias.** The coin chose `{label}`, but {TRIES} draws in its box found \
                 no free point of it: uniform over the free space.\n"
            ),
            (None, _) => format!(
                "- **Uniform.** The goal-bias coin (p = {GOAL_BIAS}) said no: uniform over the \
                 free space.\n"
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
    last: GoalBiasedDecision,
}

impl GoalBiasedSampler {
    fn new(problem: &Problem) -> GoalBiasedSampler {
        let regions = (0..problem.workspace.regions.len())
            .filter(|&r| problem.region_letter(r) != 0)
            .collect();
        GoalBiasedSampler {
            regions,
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
        self.last = GoalBiasedDecision::default();
        if !self.regions.is_empty() && rng.random_bool(GOAL_BIAS) {
            let r = self.regions[rng.random_range(0..self.regions.len())];
            let region = &problem.workspace.regions[r];
            let b = region.polygon.aabb();
            self.last.region = Some((r, region.label.clone()));
            self.last.centre = Some(region.polygon.centroid());
            for _ in 0..TRIES {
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

/// The command line: `[SCENARIO] [--seed N] [--record FILE.rrd]`.
fn args() -> Result<(PathBuf, u64, Option<PathBuf>), String> {
    let mut scenario = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/case_study.toml"
    ));
    let (mut seed, mut record) = (1, None);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seed" => {
                let v = it.next().ok_or("--seed needs a number")?;
                seed = v.parse().map_err(|_| format!("--seed {v}: not a number"))?;
            }
            "--record" => record = Some(PathBuf::from(it.next().ok_or("--record needs a file")?)),
            other if other.starts_with("--") => return Err(format!("unknown option {other}")),
            other => scenario = PathBuf::from(other),
        }
    }
    Ok((scenario, seed, record))
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let (path, seed, record) = args()?;
    let (sc, problem) = load_problem(&path, None).map_err(|e| e.to_string())?;
    let sampler = GoalBiasedSampler::new(&problem);
    let budget = Budget::from_config(&problem.config);
    let name = sampler.name();
    let rec = record
        .as_deref()
        .map(|p| {
            let header = RecordingHeader::new(sc.name.clone(), sc.source.clone(), [name]);
            Recording::save(p, header).map_err(|e| e.to_string())
        })
        .transpose()?;
    let recorder = rec.as_ref().map(|r| {
        r.recorder(RunSpec {
            strategy: name.to_string(),
            seed,
            budget,
            command_line: Some(std::env::args().collect::<Vec<_>>().join(" ")),
        })
    });
    let outcome = Planner::new(&problem, sampler, recorder, seed, budget).run();
    if let Some(rec) = rec {
        let done = rec.finish().map_err(|e| e.to_string())?;
        if let Some(p) = done.path {
            println!("recording written to {}", p.display());
        }
    }
    let o = outcome.map_err(|e| format!("{}: {e}", sc.origin))?;
    println!(
        "{}: {name} plan in {} prefix iterations ({} nodes), {} suffix iterations, cost {:.4}",
        sc.name,
        o.stats.prefix.iterations,
        o.stats.prefix.nodes,
        o.stats.suffix.iterations,
        o.plan.total
    );
    Ok(())
}
