//! From files to a planning problem: a scenario, its formula translated (or an
//! automaton read from HOA), checked against the scenario's regions.

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::buchi::{self, Buchi, TranslateOptions};
use crate::ltl;
use crate::nn::{ModelError, Models};
use crate::planner::{PlanError, Problem};
use crate::sampling::{BiasedSampler, Sampler, UniformSampler};
use crate::workspace::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};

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
    pub fn parse(s: &str) -> Result<Strategy, TaskError> {
        match s.trim() {
            "uniform" => Ok(Strategy::Uniform),
            "biased" => Ok(Strategy::Biased),
            "nn" => Ok(Strategy::Nn),
            other => Err(TaskError::StrategyUnavailable(format!(
                "unknown strategy '{other}' (expected uniform, biased or nn)"
            ))),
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
    ) -> Result<Box<dyn Sampler>, TaskError> {
        Ok(match self {
            Strategy::Uniform => Box::new(UniformSampler),
            Strategy::Biased => Box::new(BiasedSampler::new(problem)),
            Strategy::Nn => {
                let models = models.ok_or_else(|| {
                    TaskError::StrategyUnavailable(
                        "nn: no models loaded (pass --models DIR)".into(),
                    )
                })?;
                Box::new(BiasedSampler::guided(problem, models.clone())?)
            }
        })
    }
}

/// Loads the models of `dir` when any of `strategies` needs them.
pub fn models_for(strategies: &[Strategy], dir: &Path) -> Result<Option<Models>, TaskError> {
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

/// What can go wrong between the files and a problem.
#[derive(Debug, Error)]
pub enum TaskError {
    /// The scenario file is broken.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The scenario's formula does not parse.
    #[error("{origin}: formula: {message}\n{rendered}")]
    Formula {
        /// The scenario file.
        origin: String,
        /// The parser's message.
        message: String,
        /// The formula with a caret under the error.
        rendered: String,
    },
    /// Translation failed (e.g. the state limit).
    #[error("{origin}: formula: {source}")]
    Translate {
        /// The scenario file.
        origin: String,
        /// The translator's error.
        source: buchi::TranslateError,
    },
    /// The HOA file could not be read or parsed.
    #[error("{path}: {message}")]
    Automaton {
        /// The HOA file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The planner refused the problem.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// A model file is missing, corrupt or incompatible.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Strategy not known or not available.
    #[error("{0}")]
    StrategyUnavailable(String),
}

/// Loads a scenario and builds its planning problem. With `automaton`, the
/// automaton comes from that HOA file (its propositions must be backed by the
/// scenario's regions) instead of translating the scenario's formula.
pub fn load_problem(
    scenario_path: &Path,
    automaton: Option<&Path>,
) -> Result<(Scenario, Problem), TaskError> {
    let scenario = Scenario::load(scenario_path)?;
    let problem = problem_of(&scenario, automaton)?;
    Ok((scenario, problem))
}

/// Builds the planning problem of a scenario with an automaton given as HOA
/// text (`origin` names it in errors), e.g. the one a recording embeds.
pub fn problem_with_hoa(
    scenario: &Scenario,
    hoa: &str,
    origin: &Path,
) -> Result<Problem, TaskError> {
    let buchi = automaton_of(scenario, hoa, origin)?;
    problem_with(scenario, buchi)
}

/// The planning problem of a scenario with a given automaton.
pub fn problem_with(scenario: &Scenario, buchi: Buchi) -> Result<Problem, TaskError> {
    Ok(Problem::new(
        scenario.name.clone(),
        scenario.formula.clone(),
        scenario.workspace.clone(),
        buchi,
        scenario.planner.clone(),
    )?)
}

fn automaton_of(scenario: &Scenario, hoa: &str, origin: &Path) -> Result<Buchi, TaskError> {
    let limit = TranslateOptions::default().max_states;
    // The cap applies while reading: nothing per state is allocated beyond it.
    let aut = buchi::hoa::parse_limited(hoa, limit).map_err(|e| TaskError::Automaton {
        path: origin.to_path_buf(),
        message: e.to_string(),
    })?;
    if aut.num_states() > limit {
        return Err(TaskError::Automaton {
            path: origin.to_path_buf(),
            message: format!(
                "{} states: the planner takes automata of at most {limit} states",
                aut.num_states()
            ),
        });
    }
    scenario.check_propositions_with(&aut.props, scenario.planner.allow_unbacked)?;
    // The robot is in at most one region: keep only what such letters can do.
    Ok(aut.restrict_exclusive())
}

/// Builds the planning problem of a loaded scenario.
pub fn problem_of(scenario: &Scenario, automaton: Option<&Path>) -> Result<Problem, TaskError> {
    let formula = ltl::parse(&scenario.formula).map_err(|e| TaskError::Formula {
        origin: scenario.origin.clone(),
        message: e.to_string(),
        rendered: e.render(&scenario.formula),
    })?;
    let buchi: Buchi = match automaton {
        None => {
            scenario.check_propositions_with(&formula.props(), scenario.planner.allow_unbacked)?;
            buchi::translate(
                &formula,
                &TranslateOptions {
                    exclusive: true,
                    ..TranslateOptions::default()
                },
            )
            .map_err(|source| TaskError::Translate {
                origin: scenario.origin.clone(),
                source,
            })?
        }
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| TaskError::Automaton {
                path: path.to_path_buf(),
                message: format!("cannot read: {e}"),
            })?;
            automaton_of(scenario, &text, path)?
        }
    };
    problem_with(scenario, buchi)
}
