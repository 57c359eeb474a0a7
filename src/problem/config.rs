//! Planner parameters: the `[planner]` table of a scenario file.

use serde::{Deserialize, Serialize};

use crate::workspace::GuideMode;

/// TL-RRT* and sampler parameters. Every field has the reference default
/// (`shared/reference-notes.md`); a scenario's `[planner]` table overrides any of them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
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
    /// Probability of picking `q_closest` among the tree nodes closest (in the
    /// automaton) to the chosen accepting state (biased sampling, S-2).
    pub p_closest: f64,
    /// Probability of sampling toward the target rather than uniformly (biased, S-6).
    pub y_rand: f64,
    /// Probability of following the networks' predictions (NN-guided, C-1).
    pub alpha: f64,
    /// Probability that a draw with a target region (S-4) samples inside
    /// that region's free part instead of S-6 or C-2 (biased and NN-guided
    /// alike). 0, the paper's algorithm, by default; draws no random number
    /// when 0. Written to scenario files only when set.
    #[serde(skip_serializing_if = "is_zero")]
    pub p_region: f64,
    /// The power C-2 raises its heatmap to before drawing from it (NN-guided
    /// and its ablation arms): above 1 it sharpens the heatmap, drawing more
    /// often from its hot cells. 1, the paper's algorithm (the heatmap as a
    /// distribution), by default. Written to scenario files only when set.
    #[serde(skip_serializing_if = "is_one")]
    pub heat_power: f64,
    /// Standard deviation of the biased sample's distance, as a fraction of the
    /// workspace's length scale (the square root of its free area).
    pub distance_sd: f64,
    /// Standard deviation of the biased sample's heading, in radians.
    pub heading_sd: f64,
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
    /// Where the biased steps (S-5, and NN-guided sampling's fallback) find
    /// the next vertex toward a target: `graph`, the exact visibility graph
    /// (the default), or `grid`, the grid guide ([`crate::workspace::guide`]).
    /// Written to scenario files only when set.
    #[serde(skip_serializing_if = "GuideMode::is_default")]
    pub guide: GuideMode,
    /// Accept formula propositions that label no region (they are then never
    /// true) instead of refusing the scenario.
    pub allow_unbacked: bool,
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

/// Whether `v` is 0 (a key left out of written files at its default).
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Whether `v` is 1 (a key left out of written files at its default).
fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// The largest `heat_power` accepted: a power of a heatmap in (0, 1] past
/// this leaves only its hottest cell.
pub const MAX_HEAT_POWER: f64 = 16.0;

impl PlannerConfig {
    /// Checks every parameter's range; on failure, the key and what is wrong.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let unit = [
            ("lambda", self.lambda),
            ("p_closest", self.p_closest),
            ("y_rand", self.y_rand),
            ("alpha", self.alpha),
            ("p_region", self.p_region),
        ];
        for (key, v) in unit {
            if !(0.0..=1.0).contains(&v) {
                return Err((key, format!("{v} is not in [0, 1]")));
            }
        }
        let positive = [
            ("step_size", self.step_size),
            ("distance_sd", self.distance_sd),
            ("max_seconds", self.max_seconds),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err((key, format!("{v} is not a finite number > 0")));
            }
        }
        if !(self.heading_sd.is_finite() && self.heading_sd >= 0.0) {
            return Err((
                "heading_sd",
                format!("{} is not a finite number >= 0", self.heading_sd),
            ));
        }
        if !(self.heat_power.is_finite()
            && self.heat_power > 0.0
            && self.heat_power <= MAX_HEAT_POWER)
        {
            return Err((
                "heat_power",
                format!(
                    "{} is not a number in (0, {MAX_HEAT_POWER}]",
                    self.heat_power
                ),
            ));
        }
        if self.max_iterations == 0 {
            return Err(("max_iterations", "must be at least 1".to_string()));
        }
        Ok(())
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
            p_closest: 0.9,
            y_rand: 0.8,
            alpha: 0.8,
            p_region: 0.0,
            heat_power: 1.0,
            neighbours: Neighbours::Radius,
            guide: GuideMode::Graph,
            distance_sd: 1.0 / 3.0,
            heading_sd: std::f64::consts::PI / 108.0,
            allow_unbacked: false,
        }
    }
}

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
