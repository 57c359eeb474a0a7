//! How each `x_rand` is drawn: one [`Sampler`] trait, one implementation per
//! strategy. Every draw returns, besides the point, the [`Decision`] that
//! produced it, so that a recording can say why the sample was drawn.
//!
//! May import: `buchi`, `workspace`, `problem`, `tree`, `nn`; never `planner` (the planner calls samplers) or `recording` (a decision sketches itself into any `Sketch`) (the README's code map; `tests/structure.rs` checks it).

mod biased;
mod explain;
pub mod sketch;
pub mod steps;
mod strategy;
mod uniform;

pub use biased::{BiasedDecision, BiasedSampler, NnDecision, Target};
pub use explain::Names;
pub use strategy::{Strategy, StrategyError, models_for};
pub use uniform::UniformSampler;

use crate::buchi::StateId;
use crate::nn::Predictions;
use crate::problem::Problem;
use crate::tree::{Phase, Tree};
use crate::workspace::Point;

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
}

/// A sample point and why it was drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// `x_rand`.
    pub point: Point,
    /// The decision that produced it.
    pub decision: Decision,
}

/// The decision behind a sample.
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Uniform over the free space.
    Uniform,
    /// Biased sampling, steps S-1 to S-6 of the paper.
    Biased(Box<BiasedDecision>),
}

/// A sampling strategy. The planner asks it for points without knowing how they are made.
pub trait Sampler {
    /// The strategy's name, as on the command line (`uniform`, `biased`, `nn`).
    fn name(&self) -> &'static str;

    /// Draws `x_rand` for the next iteration.
    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Sample;

    /// Called once per tree, holding only its root, before the tree's clock
    /// starts: a strategy with networks runs them here and returns what they
    /// predicted (the planner passes it to the observer).
    fn tree_started(&mut self, _ctx: &SampleContext<'_>) -> Result<Option<&Predictions>, String> {
        Ok(None)
    }
}

impl<S: Sampler + ?Sized> Sampler for &mut S {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn tree_started(&mut self, ctx: &SampleContext<'_>) -> Result<Option<&Predictions>, String> {
        (**self).tree_started(ctx)
    }
    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Sample {
        (**self).sample(ctx, rng)
    }
}

impl<S: Sampler + ?Sized> Sampler for Box<S> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn tree_started(&mut self, ctx: &SampleContext<'_>) -> Result<Option<&Predictions>, String> {
        (**self).tree_started(ctx)
    }
    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Sample {
        (**self).sample(ctx, rng)
    }
}
