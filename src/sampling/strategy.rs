//! The strategies by name: one table ([`strategies!`] below) from which the
//! typed [`Strategy`], its command-line names, its list, its colour and the
//! one place that builds its sampler all follow. Adding a strategy is its
//! sampler's file plus one row here.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::{BiasedSampler, Sampler, UniformSampler};
use crate::nn::{ModelError, ModelSource, Models};
use crate::problem::Problem;

/// Why a strategy cannot be had.
#[derive(Debug, Error)]
pub enum StrategyError {
    /// A name that is no strategy.
    #[error("unknown strategy '{name}' (expected one of: {})", Strategy::names().join(", "))]
    Unknown {
        /// The name given.
        name: String,
    },
    /// The strategy runs networks and none were loaded.
    #[error("{0}: no models loaded")]
    NoModels(Strategy),
    /// The models do not load, or do not fit the problem.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// An ablation arm's stand-in cannot be made for the problem.
    #[error("{strategy}: {message}")]
    Arm {
        /// The arm.
        strategy: Strategy,
        /// Why.
        message: String,
    },
}

/// The table of strategies: `Variant = "name", colour, needs models, |problem,
/// models| sampler`, each with its doc line.
macro_rules! strategies {
    ($(
        $(#[doc = $doc:literal])+
        $variant:ident = $name:literal, $color:expr, models: $models:literal, main: $main:literal,
        |$p:ident, $r:ident| $build:expr;
    )+) => {
        /// A sampling strategy, as named on the command line and in recordings.
        #[derive(
            Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
        )]
        pub enum Strategy {
            $(
                $(#[doc = $doc])+
                #[serde(rename = $name)]
                $variant,
            )+
        }

        impl Strategy {
            /// Every strategy, in the table's order.
            pub const ALL: &'static [Strategy] = &[$(Strategy::$variant),+];

            /// The command-line name.
            pub const fn name(self) -> &'static str {
                match self {
                    $(Strategy::$variant => $name,)+
                }
            }

            /// The strategy's colour wherever strategies are told apart
            /// (benchmark plots, compare recordings).
            pub const fn color(self) -> [u8; 3] {
                match self {
                    $(Strategy::$variant => $color,)+
                }
            }

            /// Whether the strategy runs the networks of a models directory.
            pub const fn needs_models(self) -> bool {
                match self {
                    $(Strategy::$variant => $models,)+
                }
            }

            /// Whether the strategy is one of the paper's (what `compare`
            /// and `bench` run by default), not an ablation arm.
            pub const fn is_main(self) -> bool {
                match self {
                    $(Strategy::$variant => $main,)+
                }
            }

            /// The sampler of this strategy for `problem`; a strategy with
            /// networks needs `models` (see [`crate::nn::ModelSource`]) and a
            /// problem that fits them.
            pub fn sampler(
                self,
                problem: &Problem,
                models: Option<&Models>,
            ) -> Result<Box<dyn Sampler>, StrategyError> {
                match self {
                    $(Strategy::$variant => {
                        let ($p, $r) = (problem, models);
                        $build
                    })+
                }
            }
        }
    };
}

strategies! {
    /// Uniform over the free space.
    Uniform = "uniform", [112, 112, 112], models: false, main: true,
        |_p, _r| Ok(Box::new(UniformSampler));
    /// Biased toward the automaton's accepting states (S-1 to S-6).
    Biased = "biased", [31, 119, 180], models: false, main: true,
        |p, _r| Ok(Box::new(BiasedSampler::new(p)));
    /// NN-guided: the biased steps with StateNet and PathNet (C-1, C-2).
    Nn = "nn", [148, 52, 160], models: true, main: true,
        |p, r| nn_sampler(p, r, "nn");
    /// Ablation: NN-guided with a flat heatmap in C-2 (no PathNet).
    NnFlat = "nn-flat", [227, 119, 194], models: true, main: false,
        |p, r| nn_sampler(p, r, "nn-flat");
    /// Ablation: NN-guided with a hand prior on the task's regions in C-2 (no PathNet).
    NnRegions = "nn-regions", [44, 160, 44], models: true, main: false,
        |p, r| nn_sampler(p, r, "nn-regions");
    /// Ablation: NN-guided with the hand prior's region blobs in C-2, each weighted by PathNet's heat in its region.
    NnWeighted = "nn-weighted", [152, 223, 138], models: true, main: false,
        |p, r| nn_sampler(p, r, "nn-weighted");
    /// Ablation: NN-guided with the optimal path's cells in C-2 (PathNet's label, an upper bound).
    NnOracle = "nn-oracle", [188, 189, 34], models: true, main: false,
        |p, r| nn_sampler(p, r, "nn-oracle");
    /// Ablation: NN-guided without StateNet (alpha = 0).
    NnNostate = "nn-nostate", [23, 190, 207], models: true, main: false,
        |p, r| nn_sampler(p, r, "nn-nostate");
    /// Ablation: NN-guided, the suffix trees reusing the prefix tree's predictions.
    NnReuse = "nn-reuse", [140, 86, 75], models: true, main: false,
        |p, r| nn_sampler(p, r, "nn-reuse");
}

/// The sampler of the NN-guided strategy or one of its ablation arms.
#[cfg(feature = "nn")]
fn nn_sampler(
    problem: &Problem,
    models: Option<&Models>,
    name: &str,
) -> Result<Box<dyn Sampler>, StrategyError> {
    use super::ablation::Arm;
    let strategy = Strategy::parse(name)?;
    let models = models.ok_or(StrategyError::NoModels(strategy))?;
    let arm = match strategy {
        Strategy::NnFlat => Arm::Flat,
        Strategy::NnRegions => Arm::Regions,
        Strategy::NnWeighted => Arm::Weighted,
        Strategy::NnOracle => Arm::Oracle,
        Strategy::NnNostate => Arm::NoState,
        Strategy::NnReuse => Arm::Reuse,
        _ => Arm::Full,
    };
    match super::NnSampler::arm(problem, models.clone(), arm) {
        Ok(s) => Ok(Box::new(s)),
        Err(super::ArmError::Model(e)) => Err(StrategyError::Model(e)),
        Err(super::ArmError::Stand(message)) => Err(StrategyError::Arm { strategy, message }),
    }
}

#[cfg(not(feature = "nn"))]
fn nn_sampler(
    _problem: &Problem,
    _models: Option<&Models>,
    _name: &str,
) -> Result<Box<dyn Sampler>, StrategyError> {
    Err(StrategyError::Model(ModelError::FeatureOff))
}

impl Strategy {
    /// Every strategy's name, in the table's order.
    pub fn names() -> Vec<&'static str> {
        Strategy::ALL.iter().map(|s| s.name()).collect()
    }

    /// The paper's strategies (uniform, biased, nn): the default of
    /// `compare` and `bench`.
    pub fn main() -> Vec<Strategy> {
        Strategy::ALL
            .iter()
            .copied()
            .filter(|s| s.is_main())
            .collect()
    }

    /// The strategies that need no model files.
    pub fn model_free() -> impl Iterator<Item = Strategy> {
        Strategy::ALL.iter().copied().filter(|s| !s.needs_models())
    }

    /// Parses a name (as in `--strategies` lists and recordings).
    pub fn parse(s: &str) -> Result<Strategy, StrategyError> {
        let s = s.trim();
        Strategy::ALL
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| StrategyError::Unknown {
                name: s.to_string(),
            })
    }
}

impl std::str::FromStr for Strategy {
    type Err = StrategyError;
    fn from_str(s: &str) -> Result<Strategy, StrategyError> {
        Strategy::parse(s)
    }
}

impl AsRef<str> for Strategy {
    fn as_ref(&self) -> &str {
        self.name()
    }
}

impl clap::ValueEnum for Strategy {
    fn value_variants<'a>() -> &'a [Self] {
        Strategy::ALL
    }
    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.name()))
    }
}

/// Loads the models of `source` when any of `strategies` needs them.
pub fn models_for(
    strategies: &[Strategy],
    source: &ModelSource,
) -> Result<Option<Models>, ModelError> {
    if strategies.iter().any(|s| s.needs_models()) {
        Ok(Some(source.load()?))
    } else {
        Ok(None)
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
