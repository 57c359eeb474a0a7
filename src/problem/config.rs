//! Planner parameters: the `[planner]` table of a scenario file. Each
//! strategy's own settings are its `[sampler.NAME]` table
//! ([`crate::sampling::settings`]).

use serde::{Deserialize, Serialize};

/// TL-RRT*'s parameters. Every field has the reference default
/// (`shared/reference-notes.md`); a scenario's `[planner]` table overrides
/// any of them. An unknown key is refused when the table is checked
/// ([`PlannerConfig::validate`]; the keys that moved to `[sampler.*]` are
/// kept in [`PlannerConfig::moved`] until loading moves them).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlannerConfig {
    /// Weight of the prefix cost: `J = lambda * J_pre + (1 - lambda) * J_suf`.
    pub lambda: f64,
    /// Iteration budget of each tree (`n_max`).
    pub max_iterations: usize,
    /// Reserved: a wall-clock budget in seconds. Runs stop on iteration budgets
    /// only, so that they are deterministic; this value is checked and recorded.
    pub max_seconds: f64,
    /// Steering step size as a fraction of the workspace's length scale, the
    /// square root of its free area ([`crate::problem::Problem::length_scale`]).
    pub step_size: f64,
    /// Suffix trees to grow at most, one per prefix goal in the order of
    /// `lambda * prefix + (1 - lambda) * (a lower bound of the suffix)`;
    /// 0 means every prefix goal.
    pub max_suffix_trees: usize,
    /// Which nodes a new node may take as its parent and rewire: those
    /// within RRT*'s shrinking radius (the paper's, by default), or, once a
    /// tree refines, the k nearest (k-nearest RRT*, whose work per
    /// iteration stays flat as a refining tree packs its nodes). Written to
    /// scenario files only when set.
    #[serde(skip_serializing_if = "Neighbours::is_radius")]
    pub neighbours: Neighbours,
    /// Accept formula propositions that label no region (they are then never
    /// true) instead of refusing the scenario.
    pub allow_unbacked: bool,
    /// Keys that moved to the strategies' own tables (`[sampler.biased]`,
    /// `[sampler.nn]`; see [`MOVED_KEYS`]),
    /// still read here for old scenario files and recordings: loading moves
    /// them where they belong, with a deprecation note. Never written.
    #[serde(flatten, skip_serializing)]
    pub moved: toml::Table,
}

/// The near set of an extension: which existing nodes a new node may
/// connect to (its parent candidates and the nodes it may rewire).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Neighbours {
    /// The nodes within `min(gamma (log n / n)^(1/2), step_size)` times the
    /// length scale (RRT*'s radius; the paper's and the default).
    #[default]
    Radius,
    /// While a tree refines (from its first goal on): the
    /// `ceil(e (1 + 1/2) ln(n + 1))` nodes nearest to the new point (with
    /// any as near as the last of them), within `step_size` times the
    /// length scale (k-nearest RRT*, as OMPL's `RRTstar` offers). Until
    /// its first goal a tree uses the radius, so first plans are the
    /// radius rule's: the k nearest alone found fewer first plans (706 of
    /// 720 bench runs for biased, 451 for uniform, against 720 and 590).
    KNearest,
}

impl Neighbours {
    /// Whether this is the default, [`Neighbours::Radius`].
    pub fn is_radius(&self) -> bool {
        *self == Neighbours::Radius
    }
}

impl PlannerConfig {
    /// Checks every parameter's range; on failure, the key and what is wrong.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(0.0..=1.0).contains(&self.lambda) {
            return Err(("lambda", format!("{} is not in [0, 1]", self.lambda)));
        }
        let positive = [
            ("step_size", self.step_size),
            ("max_seconds", self.max_seconds),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err((key, format!("{v} is not a finite number > 0")));
            }
        }
        if self.max_iterations == 0 {
            return Err(("max_iterations", "must be at least 1".to_string()));
        }
        if let Some(key) = self.moved.keys().next() {
            return Err((
                "planner",
                format!(
                    "unknown key `{key}` (a strategy's key belongs in its [sampler.NAME] table)"
                ),
            ));
        }
        Ok(())
    }

    /// Takes the keys that moved to the strategies' tables out of this table.
    pub fn take_moved(&mut self) -> toml::Table {
        std::mem::take(&mut self.moved)
    }
}

impl Default for PlannerConfig {
    fn default() -> Self {
        PlannerConfig {
            lambda: 0.2,
            max_iterations: 4000,
            max_seconds: 200.0,
            max_suffix_trees: 8,
            step_size: 0.8,
            neighbours: Neighbours::Radius,
            allow_unbacked: false,
            moved: toml::Table::new(),
        }
    }
}

/// The `[planner]` keys that moved to the strategies' tables, and which
/// tables they moved to: a scenario (or a recording) that still sets them
/// under `[planner]` has them moved there, with a deprecation note.
pub const MOVED_KEYS: &[(&str, &[&str])] = &[
    ("p_closest", &["biased", "nn"]),
    ("y_rand", &["biased", "nn"]),
    ("distance_sd", &["biased", "nn"]),
    ("heading_sd", &["biased", "nn"]),
    ("p_region", &["biased", "nn"]),
    ("guide", &["biased", "nn"]),
    ("alpha", &["nn"]),
    ("heat_power", &["nn"]),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// `neighbours` is left out of written files at its default and
    /// written as the scenario key otherwise, and reads back the same (a
    /// recording keeps its runs' `[planner]` table this way; `reproduce`
    /// replans from it).
    #[test]
    fn neighbours_round_trips_through_toml() {
        let default = toml::to_string(&PlannerConfig::default()).expect("toml");
        assert!(!default.contains("neighbours"), "{default}");
        let knn = PlannerConfig {
            neighbours: Neighbours::KNearest,
            ..PlannerConfig::default()
        };
        let text = toml::to_string(&knn).expect("toml");
        assert!(text.contains("neighbours = \"k-nearest\""), "{text}");
        let back: PlannerConfig = toml::from_str(&text).expect("parse");
        assert_eq!(back, knn);
        let radius: PlannerConfig = toml::from_str("neighbours = \"radius\"").expect("parse");
        assert_eq!(radius, PlannerConfig::default());
    }
}
