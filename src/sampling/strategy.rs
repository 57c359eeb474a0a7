//! The strategies by name: a typed value from the command line to the
//! recording header and back, and the one place that builds a strategy's
//! sampler from what it needs (the problem; the models, for `nn`).

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::{BiasedSampler, Sampler, UniformSampler};
use crate::nn::{ModelError, Models};
use crate::problem::Problem;

/// Why a strategy cannot be had.
#[derive(Debug, Error)]
pub enum StrategyError {
    /// A name that is no strategy.
    #[error("unknown strategy '{0}' (expected uniform, biased or nn)")]
    Unknown(String),
    /// The strategy runs networks and none were loaded.
    #[error("{0}: no models loaded")]
    NoModels(Strategy),
    /// The models do not load, or do not fit the problem.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// A sampling strategy, as named on the command line and in recordings.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    clap::ValueEnum,
    Serialize,
    Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Uniform over the free space.
    Uniform,
    /// Biased toward the automaton's accepting states (S-1 to S-6).
    Biased,
    /// NN-guided: the biased steps with StateNet and PathNet (C-1, C-2).
    Nn,
}

impl Strategy {
    /// Every strategy.
    pub const ALL: [Strategy; 3] = [Strategy::Uniform, Strategy::Biased, Strategy::Nn];
    /// The strategies that need no model files.
    pub const MODEL_FREE: [Strategy; 2] = [Strategy::Uniform, Strategy::Biased];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Uniform => "uniform",
            Strategy::Biased => "biased",
            Strategy::Nn => "nn",
        }
    }

    /// Parses a name (as in `--strategies` lists and recordings).
    pub fn parse(s: &str) -> Result<Strategy, StrategyError> {
        match s.trim() {
            "uniform" => Ok(Strategy::Uniform),
            "biased" => Ok(Strategy::Biased),
            "nn" => Ok(Strategy::Nn),
            other => Err(StrategyError::Unknown(other.to_string())),
        }
    }

    /// The strategy's colour wherever strategies are told apart (benchmark
    /// plots, compare recordings): grey, blue, purple.
    pub const fn color(self) -> [u8; 3] {
        match self {
            Strategy::Uniform => [112, 112, 112],
            Strategy::Biased => [31, 119, 180],
            Strategy::Nn => [148, 52, 160],
        }
    }

    /// Whether the strategy runs the networks of a models directory.
    pub fn needs_models(self) -> bool {
        self == Strategy::Nn
    }

    /// The sampler of this strategy for `problem`; the NN strategy needs
    /// `models` (see [`Models::load`]) and a problem that fits the networks.
    pub fn sampler(
        self,
        problem: &Problem,
        models: Option<&Models>,
    ) -> Result<Box<dyn Sampler>, StrategyError> {
        Ok(match self {
            Strategy::Uniform => Box::new(UniformSampler),
            Strategy::Biased => Box::new(BiasedSampler::new(problem)),
            Strategy::Nn => {
                let models = models.ok_or(StrategyError::NoModels(self))?;
                Box::new(BiasedSampler::guided(problem, models.clone())?)
            }
        })
    }
}

/// Loads the models of `dir` when any of `strategies` needs them.
pub fn models_for(strategies: &[Strategy], dir: &Path) -> Result<Option<Models>, ModelError> {
    if strategies.iter().any(|s| s.needs_models()) {
        Ok(Some(Models::load(dir)?))
    } else {
        Ok(None)
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
