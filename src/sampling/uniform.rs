//! Uniform sampling over the free space.

use super::{Decision, Names, PlannerRng, SampleContext, Sampler};
use crate::workspace::Point;

/// `x_rand` uniform over `W_free` (by rejection within the bounds).
#[derive(Clone, Copy, Debug, Default)]
pub struct UniformSampler;

/// A uniform draw: nothing was chosen but the point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UniformDecision;

impl Decision for UniformDecision {
    fn headline(&self, _names: &Names<'_>) -> String {
        "uniform sample over the free space".to_string()
    }

    fn details(&self, _names: &Names<'_>, out: &mut String) {
        out.push_str(
            "- **Uniform.** `x_rand` uniform over the free space; the automaton plays no part.\n",
        );
    }
}

impl Sampler for UniformSampler {
    fn name(&self) -> &'static str {
        "uniform"
    }

    fn sample(&mut self, ctx: &SampleContext<'_>, rng: &mut PlannerRng) -> Point {
        ctx.problem.sample_free(rng)
    }

    fn decision(&self) -> &dyn Decision {
        &UniformDecision
    }
}
