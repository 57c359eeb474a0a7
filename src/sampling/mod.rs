//! How each `x_rand` is drawn: one [`Sampler`] trait, one implementation per
//! strategy, each its own file and a peer of the others (as OMPL's state
//! samplers plug into one planner). A draw returns the point; the sampler
//! keeps the [`Decision`] behind its last draw and lends it on request, so
//! that a recording can say why the sample was drawn while a run nobody
//! watches allocates nothing for it. A strategy that prepares something per
//! tree (the NN-guided one runs its networks) returns it as [`Guidance`],
//! which observers show without knowing what made it.
//!
//! May import: `buchi`, `workspace`, `problem`, `tree`, `optimum` (the
//! `nn-oracle` ablation's heatmap), `nn`; never `planner` (the planner calls samplers) or `recording` (a decision sketches itself into any `Sketch`) (the README's code map; `tests/structure.rs` checks it).

#[cfg(feature = "nn")]
pub mod ablation;
mod arm;
mod assign;
mod biased;
mod explain;
#[cfg(feature = "nn")]
mod nn;
pub mod settings;
pub mod sketch;
pub mod steps;
mod strategy;
mod uniform;

pub use arm::Arm;
pub use assign::{Assignment, apply_all, check_tables, deprecated_flags};
pub use biased::{BiasedDecision, BiasedSampler, Target};
pub use explain::Names;
#[cfg(feature = "nn")]
pub use nn::{ArmError, NnChoices, NnDecision, NnSampler};
pub use settings::{BiasedSettings, HeatRect, NnSettings, NoSettings, Settings};
pub use strategy::{
    BuildFn, Registry, Resources, SettingsTable, Strategy, StrategyDef, StrategyError,
    StrategyFactory, models_for,
};
pub use uniform::{UniformDecision, UniformSampler};

use std::any::Any;

use thiserror::Error;

use crate::buchi::StateId;
use crate::problem::Problem;
use crate::tree::{Phase, Tree};
use crate::workspace::Point;
use sketch::{Datum, Frame, Sketch};

/// The random generator every planner draw comes from (seeded, portable).
pub type PlannerRng = rand_chacha::ChaCha8Rng;

/// What the sampler may look at when drawing.
#[derive(Clone, Copy, Debug)]
pub struct SampleContext<'a> {
    /// The planning problem.
    pub problem: &'a Problem,
    /// The tree being grown.
    pub tree: &'a Tree,
    /// Which tree.
    pub phase: Phase,
    /// For a suffix tree, the automaton state and point the cycle returns to.
    pub cycle: Option<(StateId, Point)>,
    /// Whether the decision will be read ([`crate::planner::Observer::reads_decisions`]):
    /// when not, a sampler may skip what only explains its draw. Never
    /// changes a draw.
    pub explain: bool,
}

/// Why a draw was made, in a strategy's own terms: every strategy has its
/// decision type, which explains itself in words ([`Decision::headline`],
/// [`Decision::details`]), draws itself ([`Decision::sketch`]) and names its
/// numbers ([`Decision::data`]). The recorder knows decisions only through
/// these methods; a test that wants the fields downcasts (`&dyn Any`).
pub trait Decision: std::fmt::Debug + Any + DecisionCopy {
    /// One short line in plain words: what was aimed at, how `x_rand` was drawn.
    fn headline(&self, names: &Names<'_>) -> String;
    /// Appends the step-by-step breakdown to `out`: one Markdown bullet per
    /// step, with the numbers and what the step means.
    fn details(&self, names: &Names<'_>, out: &mut String);
    /// Draws what the decision chose into `out` (default: nothing).
    fn sketch(&self, _frame: &Frame<'_>, _out: &mut dyn Sketch) {}
    /// The numbers the draw made, as `(entity, [(name, value)])` under the
    /// run's subtree, when the strategy records any (default: none).
    fn data(&self) -> Option<(&'static str, Vec<(&'static str, Datum)>)> {
        None
    }
}

/// An owned copy of a decision, for an observer that reads it after the
/// planner moved on (one on a thread of its own:
/// [`Background`](crate::planner::Background)). Every decision that is
/// `Clone` and `Send` has it.
pub trait DecisionCopy {
    /// The decision, boxed.
    fn boxed(&self) -> Box<dyn Decision + Send>;
}

impl<D: Decision + Clone + Send> DecisionCopy for D {
    fn boxed(&self) -> Box<dyn Decision + Send> {
        Box::new(self.clone())
    }
}

/// A map over a rectangle that a strategy draws from, as observers show it:
/// row-major, row 0 the rectangle's top (largest y), column 0 its left
/// (smallest x).
#[derive(Clone, Debug, PartialEq)]
pub struct Heatmap {
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// `width * height` values, larger where samples are likelier.
    pub values: Vec<f32>,
    /// The rectangle it covers, `(lower-left, upper-right)`: the workspace's
    /// bounds, or (for the networks' heatmaps) their square frame around
    /// them ([`crate::nn::encode::frame`]).
    pub frame: (Point, Point),
}

/// What a strategy prepared for one tree before its first iteration (its
/// tree root's guidance): a heatmap over the workspace, a weight per
/// automaton state, and the time it took. The planner reports the time
/// apart from the tree's (`inference_seconds`) and hands the guidance to
/// the observer; neither knows where it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct Guidance {
    /// Who made it, in words for a viewer ("PathNet's heatmap and StateNet's
    /// probabilities").
    pub source: &'static str,
    /// Where the strategy expects the path to run.
    pub heatmap: Option<Heatmap>,
    /// A weight in `[0, 1]` per automaton state, by state id (how likely
    /// the state is on the path).
    pub state_weights: Option<Vec<f32>>,
    /// Seconds spent making it.
    pub seconds: f64,
}

/// A sampler could not prepare a tree (e.g. a network failed to run).
#[derive(Debug, Error)]
#[error("{0}")]
pub struct SamplerError(pub String);

/// A sampling strategy. The planner asks it for points without knowing how they are made.
pub trait Sampler {
    /// The strategy's name, as on the command line (`uniform`, `biased`, `nn`).
    fn name(&self) -> &'static str;

    /// Draws `x_rand` for the next iteration.
    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Point;

    /// Why the last [`Sampler::sample`] drew its point: the sampler's own
    /// record of the draw, lent (before the first draw: a default).
    fn decision(&self) -> &dyn Decision;

    /// Called once per tree before the tree's clock starts (for a resumed
    /// prefix tree, again when it resumes): a strategy that prepares
    /// per-tree guidance makes it here and lends it (the planner passes it
    /// to the observer). Default: none.
    fn tree_started(
        &mut self,
        _ctx: &SampleContext<'_>,
    ) -> Result<Option<&Guidance>, SamplerError> {
        Ok(None)
    }

    /// Why the last [`Sampler::sample`] could not draw a point, when it
    /// could not (a strategy outside Rust whose code raised, or returned
    /// no point in the workspace): the planner then stops the run with
    /// [`crate::planner::PlanError::Sampler`] before using the point.
    /// Asked after every draw; default: never.
    fn failure(&mut self) -> Option<String> {
        None
    }

    /// The guide S-5 has used, for a strategy with one: the visibility
    /// graph or the grid guide (what `guide = "auto"` chose on this map);
    /// `None` where none was built (a strategy without S-5, or nn before
    /// its first waypoint). Default: none.
    fn guide(&self) -> Option<crate::workspace::GuideMode> {
        None
    }
}

impl<S: Sampler + ?Sized> Sampler for &mut S {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Point {
        (**self).sample(ctx, rng)
    }
    fn decision(&self) -> &dyn Decision {
        (**self).decision()
    }
    fn tree_started(&mut self, ctx: &SampleContext<'_>) -> Result<Option<&Guidance>, SamplerError> {
        (**self).tree_started(ctx)
    }
    fn failure(&mut self) -> Option<String> {
        (**self).failure()
    }
    fn guide(&self) -> Option<crate::workspace::GuideMode> {
        (**self).guide()
    }
}

impl<S: Sampler + ?Sized> Sampler for Box<S> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Point {
        (**self).sample(ctx, rng)
    }
    fn decision(&self) -> &dyn Decision {
        (**self).decision()
    }
    fn tree_started(&mut self, ctx: &SampleContext<'_>) -> Result<Option<&Guidance>, SamplerError> {
        (**self).tree_started(ctx)
    }
    fn failure(&mut self) -> Option<String> {
        (**self).failure()
    }
    fn guide(&self) -> Option<crate::workspace::GuideMode> {
        (**self).guide()
    }
}
