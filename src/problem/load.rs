//! From files to a planning problem: a scenario, its formula translated (or an
//! automaton read from HOA), checked against the scenario's regions.

use std::path::{Path, PathBuf};

use thiserror::Error;

use super::{Problem, ProblemError, Scenario, ScenarioError};
use crate::buchi::{self, Buchi, TranslateOptions};
use crate::ltl;

/// What can go wrong between the files and a problem.
#[derive(Debug, Error)]
pub enum LoadError {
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
    /// The scenario and automaton do not make a planning problem.
    #[error(transparent)]
    Problem(#[from] ProblemError),
}

/// Loads a scenario and builds its planning problem. With `automaton`, the
/// automaton comes from that HOA file (its propositions must be backed by the
/// scenario's regions) instead of translating the scenario's formula.
pub fn load_problem(
    scenario_path: &Path,
    automaton: Option<&Path>,
) -> Result<(Scenario, Problem), LoadError> {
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
) -> Result<Problem, LoadError> {
    let buchi = automaton_of(scenario, hoa, origin)?;
    problem_with(scenario, buchi)
}

/// The planning problem of a scenario with a given automaton.
pub fn problem_with(scenario: &Scenario, buchi: Buchi) -> Result<Problem, LoadError> {
    Ok(Problem::new(
        scenario.name.clone(),
        scenario.formula.clone(),
        scenario.workspace.clone(),
        buchi,
        scenario.planner.clone(),
    )?
    .with_samplers(scenario.samplers.clone()))
}

fn automaton_of(scenario: &Scenario, hoa: &str, origin: &Path) -> Result<Buchi, LoadError> {
    let limit = TranslateOptions::default().max_states;
    // The cap applies while reading: nothing per state is allocated beyond it.
    let aut = buchi::hoa::parse_limited(hoa, limit).map_err(|e| LoadError::Automaton {
        path: origin.to_path_buf(),
        message: e.to_string(),
    })?;
    if aut.num_states() > limit {
        return Err(LoadError::Automaton {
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
pub fn problem_of(scenario: &Scenario, automaton: Option<&Path>) -> Result<Problem, LoadError> {
    let formula = ltl::parse(&scenario.formula).map_err(|e| LoadError::Formula {
        origin: scenario.origin.clone(),
        message: e.to_string(),
        rendered: e.render(&scenario.formula),
    })?;
    let buchi: Buchi = match automaton {
        None => {
            let props = formula.props();
            if props.len() > crate::buchi::PlanningAutomaton::MAX_PROPS {
                return Err(ProblemError::FormulaTooManyPropositions(props.len()).into());
            }
            scenario.check_propositions_with(&props, scenario.planner.allow_unbacked)?;
            buchi::translate(
                &formula,
                &TranslateOptions {
                    exclusive: true,
                    ..TranslateOptions::default()
                },
            )
            .map_err(|source| LoadError::Translate {
                origin: scenario.origin.clone(),
                source,
            })?
        }
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| LoadError::Automaton {
                path: path.to_path_buf(),
                message: format!("cannot read: {e}"),
            })?;
            automaton_of(scenario, &text, path)?
        }
    };
    problem_with(scenario, buchi)
}
